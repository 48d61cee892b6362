#include <punctual/core/Evaluation.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace punctual {

RateInterval wilson_interval(std::size_t successes, std::size_t trials, double z) {
  RateInterval r;
  if (trials == 0) return r;
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(successes) / n;
  const double z2 = z * z;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / (1.0 + z2 / n);
  r.rate = p;
  r.low = std::max(0.0, centre - half);
  r.high = std::min(1.0, centre + half);
  return r;
}

void Confusion::add(bool predicted_miss, bool missed) {
  if (predicted_miss) {
    (missed ? true_miss : false_miss) += 1;
  } else {
    (missed ? false_meet : true_meet) += 1;
  }
}

double Confusion::precision_miss() const {
  const std::size_t predicted = true_miss + false_miss;
  return predicted == 0 ? 0.0 : static_cast<double>(true_miss) / static_cast<double>(predicted);
}

double Confusion::recall_miss() const {
  const std::size_t missed = true_miss + false_meet;
  return missed == 0 ? 0.0 : static_cast<double>(true_miss) / static_cast<double>(missed);
}

ProbabilityScore score_probabilities(const std::vector<double>& probability,
                                     const std::vector<bool>& missed, std::size_t bins) {
  if (probability.size() != missed.size()) {
    throw std::invalid_argument("score_probabilities: lengths differ");
  }
  if (bins < 1) throw std::invalid_argument("score_probabilities: bins must be >= 1");
  ProbabilityScore s;
  s.bins.resize(bins);
  for (std::size_t b = 0; b < bins; ++b) {
    s.bins[b].low = static_cast<double>(b) / static_cast<double>(bins);
    s.bins[b].high = static_cast<double>(b + 1) / static_cast<double>(bins);
  }
  std::vector<double> sum_p(bins, 0.0), sum_o(bins, 0.0);
  double brier = 0.0;
  for (std::size_t i = 0; i < probability.size(); ++i) {
    const double p = probability[i];
    if (!(p >= 0.0 && p <= 1.0)) {
      throw std::invalid_argument("score_probabilities: a probability is outside 0..1");
    }
    const double o = missed[i] ? 1.0 : 0.0;
    brier += (p - o) * (p - o);
    auto b = static_cast<std::size_t>(p * static_cast<double>(bins));
    b = std::min(b, bins - 1);
    s.bins[b].count += 1;
    sum_p[b] += p;
    sum_o[b] += o;
  }
  if (!probability.empty()) s.brier = brier / static_cast<double>(probability.size());
  for (std::size_t b = 0; b < bins; ++b) {
    if (s.bins[b].count > 0) {
      s.bins[b].mean_predicted = sum_p[b] / static_cast<double>(s.bins[b].count);
      s.bins[b].observed = sum_o[b] / static_cast<double>(s.bins[b].count);
    }
  }
  return s;
}

}  // namespace punctual
