#pragma once
/// Scores of a predictor over judged tasks: correct rate with its confidence interval,
/// confusion matrix, precision and recall of "miss", Brier score, reliability diagram.

#include <cstddef>
#include <vector>

namespace punctual {

/// A rate and its 95 % Wilson score interval.
struct RateInterval {
  double rate = 0.0;  ///< successes / trials, 0 when no trials
  double low = 0.0;   ///< lower bound, 0..1
  double high = 0.0;  ///< upper bound, 0..1
};

/// Wilson score interval for `successes` of `trials` at z (1.96 for 95 %).
RateInterval wilson_interval(std::size_t successes, std::size_t trials, double z = 1.96);

/// Confusion matrix with "miss" as the positive class.
struct Confusion {
  std::size_t true_miss = 0;    ///< predicted miss, missed
  std::size_t false_miss = 0;   ///< predicted miss, met
  std::size_t true_meet = 0;    ///< predicted meet, met
  std::size_t false_meet = 0;   ///< predicted meet, missed

  /// Adds one judged task.
  void add(bool predicted_miss, bool missed);
  /// Judged tasks.
  std::size_t total() const { return true_miss + false_miss + true_meet + false_meet; }
  /// Correct predictions.
  std::size_t correct() const { return true_miss + true_meet; }
  /// Correct rate with its 95 % interval.
  RateInterval correct_rate() const { return wilson_interval(correct(), total()); }
  /// Of the predicted misses, the share that missed (0 when none predicted).
  double precision_miss() const;
  /// Of the misses, the share predicted (0 when none missed).
  double recall_miss() const;
};

/// One bin of a reliability diagram.
struct ReliabilityBin {
  double low = 0.0;              ///< bin's lower edge of predicted probability
  double high = 0.0;             ///< bin's upper edge
  std::size_t count = 0;         ///< predictions in the bin
  double mean_predicted = 0.0;   ///< mean predicted P(miss) in the bin
  double observed = 0.0;         ///< share that missed
};

/// Probabilistic scores of P(miss) predictions against what happened.
struct ProbabilityScore {
  double brier = 0.0;                  ///< mean squared error of P(miss), 0..1
  std::vector<ReliabilityBin> bins;    ///< equal-width bins over 0..1
};

/// Brier score and reliability diagram of `probability[i]` against `missed[i]`.
/// Throws std::invalid_argument when lengths differ, a probability is outside 0..1, or
/// bins < 1.
ProbabilityScore score_probabilities(const std::vector<double>& probability,
                                     const std::vector<bool>& missed, std::size_t bins = 10);

}  // namespace punctual
