#pragma once
// Pieces shared by the DDS benches: a latch for echoed sequence numbers, interleaved
// measurement of several variants, percentiles and the result table, a PKI made by
// deploy/security/make-pki.sh for the secure variants, and participant configs.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <punctual/core/Messages.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/Names.hpp>

namespace punctual::bench {

using Clock = std::chrono::steady_clock;

/// How long a bench waits for its endpoints to match: secure discovery of a dozen
/// participants in one process (pairwise handshakes) takes seconds on a loaded 2-core host.
inline constexpr std::chrono::seconds kMatchTimeout{30};

/// Waits for the echo carrying sequence number `seq` (sequence numbers only grow).
class EchoLatch {
 public:
  void arrived(std::uint64_t seq) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!any_ || seq > last_) last_ = seq;
      any_ = true;
    }
    cv_.notify_all();
  }
  bool wait(std::uint64_t seq, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return any_ && last_ >= seq; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool any_ = false;
  std::uint64_t last_ = 0;
};

/// A counter with a bounded wait for a value (e.g. events the engine has applied).
class Counter {
 public:
  void increment() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++value_;
    }
    cv_.notify_all();
  }
  std::uint64_t value() {
    std::lock_guard<std::mutex> lock(mutex_);
    return value_;
  }
  bool wait_at_least(std::uint64_t n, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return value_ >= n; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t value_ = 0;
};

/// Forwards to the engine and counts what it has applied, so a bench knows when a
/// TaskStarted or TaskFinished has been taken in.
class CountingSink : public AgentEventSink {
 public:
  explicit CountingSink(AgentEventSink& inner) : inner_(inner) {}
  void on_task_started(const TaskStarted& e) override {
    inner_.on_task_started(e);
    started.increment();
  }
  void on_progress(const TaskProgress& e) override { inner_.on_progress(e); }
  void on_goal_reached(const GoalReached& e) override { inner_.on_goal_reached(e); }
  void on_task_finished(const TaskFinished& e) override {
    inner_.on_task_finished(e);
    finished.increment();
  }

  Counter started;   ///< TaskStarted events applied
  Counter finished;  ///< TaskFinished events applied

 private:
  AgentEventSink& inner_;
};

/// Thrown by a path whose endpoints did not match within kMatchTimeout.
class NoMatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// `make()` (a path with fresh participants), made again when it throws NoMatch, at most
/// `attempts` times. Fast DDS 2.9.1 with DDS Security now and then never delivers the key
/// material of a remote endpoint ("No key material yet" warnings), which then never matches;
/// new participants go through the handshake again.
template <typename T, typename Make>
std::unique_ptr<T> build_with_retry(const std::string& what, Make make, int attempts = 3) {
  for (int attempt = 1;; ++attempt) {
    try {
      return make();
    } catch (const NoMatch& e) {
      if (attempt >= attempts) throw;
      std::fprintf(stderr, "%s: %s; building it again (attempt %d of %d)\n", what.c_str(),
                   e.what(), attempt + 1, attempts);
    }
  }
}

/// `q`-quantile (0..1) of `v`, nearest rank.
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto idx = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(idx, v.size() - 1)];
}

/// One variant under test. `once(seq)` performs one measured operation and returns its
/// latency in microseconds, or nullopt when the echo did not come back in time.
struct Variant {
  std::string name;
  std::function<std::optional<double>(std::uint64_t seq)> once;
  std::vector<double> us;  ///< recorded latencies, microseconds
  int lost = 0;
  std::uint64_t next_seq = 1;
  int baseline = -1;       ///< index of the variant it is compared with; -1: the first one
};

/// Warm-up, then blocks of `block` operations per variant in turn, so that drifts of the
/// machine (other load, frequency) hit every variant alike.
inline void measure_interleaved(std::vector<Variant>& variants, int samples, int warmup,
                                int block = 50) {
  for (Variant& v : variants) {
    for (int i = 0; i < warmup; ++i) {
      if (!v.once(v.next_seq++)) ++v.lost;
    }
    v.lost = 0;
  }
  for (int done = 0; done < samples; done += block) {
    const int n = std::min(block, samples - done);
    for (Variant& v : variants) {
      for (int i = 0; i < n; ++i) {
        if (const auto us = v.once(v.next_seq++)) {
          v.us.push_back(*us);
        } else {
          ++v.lost;
        }
      }
    }
  }
}

/// Prints one line per variant: samples, median, p99, the median's ratio to the first
/// variant and to the variant's own baseline, lost operations.
inline void print_table(const std::vector<Variant>& variants) {
  std::printf("%-50s %8s %10s %10s %9s %9s %6s\n", "variant", "samples", "median_us", "p99_us",
              "x_first", "x_base", "lost");
  const double first = variants.empty() ? 0.0 : percentile(variants[0].us, 0.5);
  for (const Variant& v : variants) {
    if (v.us.empty()) {
      std::printf("%-50s no samples (lost %d)\n", v.name.c_str(), v.lost);
      continue;
    }
    const double median = percentile(v.us, 0.5);
    const double p99 = percentile(v.us, 0.99);
    std::string base = "-";
    if (v.baseline >= 0 && !variants[static_cast<std::size_t>(v.baseline)].us.empty()) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f",
                    median / percentile(variants[static_cast<std::size_t>(v.baseline)].us, 0.5));
      base = buf;
    }
    std::printf("%-50s %8zu %10.1f %10.1f %9.2f %9s %6d\n", v.name.c_str(), v.us.size(), median,
                p99, first > 0 ? median / first : 1.0, base.c_str(), v.lost);
  }
}

/// A PKI for the secure variants: `dir` when given (made by make-pki.sh with at least one
/// agent), else a fresh one made in a temporary directory and removed on destruction.
class BenchPki {
 public:
  explicit BenchPki(const std::string& dir) {
    if (!dir.empty()) {
      dir_ = dir;
      return;
    }
    std::string tmpl = (std::filesystem::temp_directory_path() / "punctual-bench-pki-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = tmpl;
    owned_ = true;
    const std::string command = std::string("bash '") + PUNCTUAL_MAKE_PKI + "' '" + dir_ +
                                "' --agents 1 >/dev/null";
    if (std::system(command.c_str()) != 0) {
      throw std::runtime_error("make-pki.sh failed (" + command + ")");
    }
  }
  ~BenchPki() {
    if (!owned_) return;
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  BenchPki(const BenchPki&) = delete;
  BenchPki& operator=(const BenchPki&) = delete;

  const std::string& dir() const { return dir_; }
  bool generated() const { return owned_; }

 private:
  std::string dir_;
  bool owned_ = false;
};

/// A loopback-only participant; secure with `identity` of `pki_dir` when both are given.
inline DdsConfig participant_config(int domain, const std::string& profiles,
                                    const std::string& name, const std::string& partition,
                                    const std::string& pki_dir = "",
                                    const std::string& identity = "") {
  DdsConfig c;
  c.domain_id = domain;
  c.profiles_file = profiles;
  c.participant_profile = dds::kProfileParticipantLocal;
  c.partition = partition;
  c.name = name;
  if (!pki_dir.empty() && !identity.empty()) c.security = security_from_directory(pki_dir, identity);
  return c;
}

}  // namespace punctual::bench
