#pragma once
/// punctual-monitor: a terminal dashboard. Subscribes to the service's task acceptances,
/// predictions, outcomes and summaries over DDS and prints each as it arrives, with the running correct
/// prediction rate.

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>

#include <punctual/core/Messages.hpp>

namespace punctual {

/// Turns the service's messages into terminal lines and keeps the running figures.
/// Pure: the DDS reader calls it; tests call it directly.
class MonitorPrinter {
 public:
  /// @param out where the lines go; must outlive the printer
  explicit MonitorPrinter(std::ostream& out);
  /// Prints a prediction with its terms.
  void on_prediction(const PredictionMessage& m);
  /// Prints an outcome and updates the running correct rate.
  void on_outcome(const OutcomeMessage& m);
  /// Prints an early warning (a running task's miss risk) when it says `warning`.
  void on_early_warning(const EarlyWarningMessage& m);
  /// Prints the service's acknowledgement of a task: what it expects at the start.
  void on_task_accepted(const TaskAcceptedMessage& m);
  /// Prints an environment's summary.
  void on_summary(const EnvironmentSummary& s);
  /// Outcomes seen.
  std::size_t outcomes() const { return outcomes_; }
  /// Outcomes judged (a prediction in PREDICTION mode and a completed task).
  std::size_t judged() const { return judged_; }
  /// Judged outcomes whose prediction was right.
  std::size_t correct() const { return correct_; }

 private:
  std::ostream& out_;
  std::size_t outcomes_ = 0;
  std::size_t judged_ = 0;
  std::size_t correct_ = 0;
};

}  // namespace punctual
