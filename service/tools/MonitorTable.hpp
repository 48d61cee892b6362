#pragma once
/// punctual-monitor's default view: a table of the tasks in flight (most at risk first),
/// the latest outcomes and the running correct rate, redrawn in place on a terminal.
/// Pure: the DDS reader feeds it; tests call it directly.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <iosfwd>
#include <map>
#include <string>

#include <punctual/core/Messages.hpp>

namespace punctual {

/// The tasks in flight as the service's messages describe them. Not thread-safe.
class TaskTable {
 public:
  /// @param capacity tasks kept at most (the oldest accepted is dropped beyond: a task
  ///        whose outcome never came must not grow the table for ever)
  explicit TaskTable(std::size_t capacity = 10000);

  /// A task started: a row with its deadline and what the history expects.
  void on_task_accepted(const TaskAcceptedMessage& m);
  /// A running task's P(miss) and where it is.
  void on_early_warning(const EarlyWarningMessage& m);
  /// The task's prediction at its goal.
  void on_prediction(const PredictionMessage& m);
  /// The task ended: its row goes, the outcome joins the latest ones, the rate is updated.
  void on_outcome(const OutcomeMessage& m);
  /// An environment's running figures.
  void on_summary(const EnvironmentSummary& s);

  /// Writes the table (plain text, no control characters; ids escaped).
  /// @param max_rows task rows at most; the others are counted in one line
  void render(std::ostream& out, std::size_t max_rows) const;

  /// Tasks in flight.
  std::size_t size() const { return tasks_.size(); }
  /// Outcomes judged since the start, and the right ones among them.
  std::size_t judged() const { return judged_; }
  std::size_t correct() const { return correct_; }

 private:
  struct Row {
    std::uint64_t order = 0;  ///< arrival, for dropping the oldest
    std::string robot, environment;
    Leg leg = Leg::Outbound;
    double elapsed_s = 0.0;      ///< latest known, seconds since the start
    double deadline_s = 0.0;     ///< DL, seconds
    double expected_s = 0.0;     ///< expected TT (NaN: not known), seconds
    double p_miss = -1.0;        ///< latest P(miss); < 0: not known
    bool warned = false;         ///< an early warning said so
    bool predicted = false;
    Mode mode = Mode::Learning;
    Verdict verdict = Verdict::Unknown;
  };
  Row& row(const std::string& task_id, const std::string& robot, const std::string& environment);

  std::size_t capacity_;
  std::uint64_t next_order_ = 0;
  std::map<std::string, Row> tasks_;  ///< by task id
  std::deque<std::string> recent_;    ///< latest outcomes, as lines, newest last
  std::map<std::string, EnvironmentSummary> summaries_;
  std::size_t outcomes_ = 0;
  std::size_t judged_ = 0;
  std::size_t correct_ = 0;
};

/// "12/14 = 85.7 %", or "n/a" when nothing is judged (never "0/0 = 0.0 %").
std::string format_rate(std::uint64_t correct, std::uint64_t judged);

}  // namespace punctual
