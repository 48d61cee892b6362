#include <punctual/app/Takeover.hpp>

#include <stdexcept>
#include <utility>

namespace punctual {

PublishedByLeader::PublishedByLeader(std::size_t capacity) : capacity_(capacity) {
  if (capacity_ < 1) throw std::invalid_argument("PublishedByLeader: capacity must be >= 1");
}

void PublishedByLeader::add(Seen& seen, const std::string& task_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!seen.ids.insert(task_id).second) return;
  seen.order.push_back(task_id);
  if (seen.order.size() > capacity_) {
    seen.ids.erase(seen.order.front());
    if (&seen == &predictions_) messages_.erase(seen.order.front());
    seen.order.pop_front();
  }
}

void PublishedByLeader::saw_prediction(const PredictionMessage& message) {
  add(predictions_, message.task_id);
  std::lock_guard<std::mutex> lock(mutex_);
  if (predictions_.ids.count(message.task_id) > 0) messages_[message.task_id] = message;
}

std::optional<PredictionMessage> PublishedByLeader::prediction(const std::string& task_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = messages_.find(task_id);
  if (it == messages_.end()) return std::nullopt;
  return it->second;
}

bool PublishedByLeader::has(const Seen& seen, const std::string& task_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seen.ids.count(task_id) > 0;
}

void PublishedByLeader::saw_prediction(const std::string& id) { add(predictions_, id); }
void PublishedByLeader::saw_outcome(const std::string& id) { add(outcomes_, id); }
void PublishedByLeader::saw_accepted(const std::string& id) { add(accepted_, id); }
bool PublishedByLeader::has_prediction(const std::string& id) const {
  return has(predictions_, id);
}
bool PublishedByLeader::has_outcome(const std::string& id) const { return has(outcomes_, id); }
bool PublishedByLeader::has_accepted(const std::string& id) const { return has(accepted_, id); }

std::size_t PublishedByLeader::predictions() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return predictions_.ids.size();
}

std::size_t PublishedByLeader::outcomes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return outcomes_.ids.size();
}

TakeoverOutput::TakeoverOutput(ServiceOutputSink& next,
                               std::shared_ptr<const PublishedByLeader> published)
    : next_(next), published_(std::move(published)) {
  if (!published_) throw std::invalid_argument("TakeoverOutput: no PublishedByLeader");
}

void TakeoverOutput::publish_prediction(const PredictionMessage& m) {
  if (published_->has_prediction(m.task_id)) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++skipped_;
    return;
  }
  next_.publish_prediction(m);
}

void TakeoverOutput::publish_outcome(const OutcomeMessage& m) {
  if (published_->has_outcome(m.task_id)) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++skipped_;
    return;
  }
  next_.publish_outcome(m);
}

void TakeoverOutput::publish_task_accepted(const TaskAcceptedMessage& m) {
  if (published_->has_accepted(m.task_id)) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++skipped_;
    return;
  }
  next_.publish_task_accepted(m);
}

void TakeoverOutput::publish_summary(const EnvironmentSummary& s) { next_.publish_summary(s); }
void TakeoverOutput::publish_estimate(const EstimateReply& r) { next_.publish_estimate(r); }
void TakeoverOutput::publish_early_warning(const EarlyWarningMessage& m) {
  next_.publish_early_warning(m);
}

std::uint64_t TakeoverOutput::skipped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return skipped_;
}

}  // namespace punctual
