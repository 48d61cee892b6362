#pragma once
/// Seeded random numbers for the simulation. The engine is std::mt19937_64 (its output is
/// specified by the standard); the distributions are implemented here, because the std::
/// distributions may differ between standard library versions. Same seed, same numbers.

#include <cstdint>
#include <random>
#include <string_view>

namespace punctual::sim {

/// Derives an independent seed for sub-stream `stream` of `seed` (splitmix64 finaliser),
/// so that each robot, obstacle and generator draws from its own stream.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream);

/// FNV-1a 64 hash of a name, to derive stream numbers from names.
std::uint64_t hash_name(std::string_view name);

/// A seeded generator with portable distributions.
class Rng {
 public:
  /// @param seed any value; equal seeds give equal sequences
  explicit Rng(std::uint64_t seed = 0);

  /// The next raw 64-bit value.
  std::uint64_t next();
  /// Uniform in [0, 1).
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi);
  /// Gaussian (Box-Muller), mean `mean`, standard deviation `stddev`.
  double normal(double mean, double stddev);
  /// True with probability `p` (clamped to [0, 1]).
  bool bernoulli(double p);
  /// Uniform index in [0, n); n must be > 0.
  std::size_t index(std::size_t n);

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace punctual::sim
