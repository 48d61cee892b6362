#include <punctual/engine/EngineMetrics.hpp>

namespace punctual {

const char* to_string(RejectReason reason) {
  switch (reason) {
    case RejectReason::InvalidField: return "invalid_field";
    case RejectReason::UnknownTask: return "unknown_task";
    case RejectReason::OutOfOrder: return "out_of_order";
    case RejectReason::UnknownEnvironment: return "unknown_environment";
    case RejectReason::ReusedTaskId: return "reused_task_id";
    case RejectReason::WrongRobot: return "wrong_robot";
    case RejectReason::ConflictingGoal: return "conflicting_goal";
    case RejectReason::CommandsOff: return "commands_off";
    case RejectReason::Undecodable: return "undecodable";
  }
  return "invalid";
}

namespace {
template <typename Map, typename Key>
std::uint64_t count_of(const Map& map, const Key& key) {
  auto it = map.find(key);
  return it == map.end() ? 0 : it->second;
}
}  // namespace

void CountingEngineMetrics::event_received(const std::string& environment) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++received_[environment];
}

void CountingEngineMetrics::event_rejected(const std::string& environment, RejectReason reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++rejected_[{environment, reason}];
}

void CountingEngineMetrics::held_event_applied(const std::string& environment) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++applied_[environment];
}

void CountingEngineMetrics::goal_received(const std::string& task_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++goals_;
  ++waiting_goals_[task_id];
}

void CountingEngineMetrics::prediction_published(const std::string& environment,
                                                 const std::string& task_id, Verdict verdict,
                                                 PredictorKind predictor) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++predictions_[{environment, verdict, predictor}];
  if (waiting_goals_.erase(task_id) != 0) ++paired_;
}

void CountingEngineMetrics::outcome_booked(const std::string& environment, EndReason end,
                                           bool deadline_met, std::optional<bool> correct) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++outcomes_[environment];
  if (end == EndReason::Completed && !deadline_met) ++missed_[environment];
  if (correct) {
    ++judged_[environment];
    if (*correct) ++correct_[environment];
  }
}

void CountingEngineMetrics::summary_published(const EnvironmentSummary& summary) {
  std::lock_guard<std::mutex> lock(mutex_);
  summaries_[summary.environment] = summary;
}

std::uint64_t CountingEngineMetrics::received(const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_of(received_, environment);
}

std::uint64_t CountingEngineMetrics::rejected(const std::string& environment,
                                              RejectReason reason) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_of(rejected_, std::make_pair(environment, reason));
}

std::uint64_t CountingEngineMetrics::applied(const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_of(applied_, environment);
}

std::uint64_t CountingEngineMetrics::goals() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return goals_;
}

std::uint64_t CountingEngineMetrics::predictions(const std::string& environment, Verdict verdict,
                                                 PredictorKind predictor) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_of(predictions_, std::make_tuple(environment, verdict, predictor));
}

std::uint64_t CountingEngineMetrics::paired_predictions() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return paired_;
}

std::uint64_t CountingEngineMetrics::outcomes(const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_of(outcomes_, environment);
}

std::uint64_t CountingEngineMetrics::judged(const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_of(judged_, environment);
}

std::uint64_t CountingEngineMetrics::correct(const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_of(correct_, environment);
}

std::uint64_t CountingEngineMetrics::missed(const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_of(missed_, environment);
}

std::optional<EnvironmentSummary> CountingEngineMetrics::last_summary(
    const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = summaries_.find(environment);
  if (it == summaries_.end()) return std::nullopt;
  return it->second;
}

}  // namespace punctual
