#include <punctual/dashboard/SseSession.hpp>

#include <punctual/dashboard/Sse.hpp>

namespace punctual::dashboard {

SseSession::SseSession(Dashboard& dashboard, std::optional<std::uint64_t> last_event_id)
    : dashboard_(dashboard), queue_(dashboard.subscribe(last_event_id)) {
  if (last_event_id) {
    last_sent_ = *last_event_id;
    first_snapshot_ = false;
  }
}

SseSession::~SseSession() {
  if (queue_) dashboard_.unsubscribe(queue_);
}

std::string SseSession::next(std::chrono::milliseconds wait) {
  std::string out;
  if (!queue_) return out;
  if (!started_) {
    started_ = true;
    out += sse_retry(2000);
  }
  Batch batch = queue_->take(out.empty() ? wait : std::chrono::milliseconds(0));
  if (batch.closed) closed_ = true;
  if (batch.resync) {
    // Everything up to the snapshot's seq is in it; queued events up to there are skipped.
    const EventPtr snapshot = dashboard_.snapshot_event();
    if (!first_snapshot_) dashboard_.count_resync();
    first_snapshot_ = false;
    out += sse_event(snapshot->seq, snapshot->type, snapshot->data);
    last_sent_ = snapshot->seq;
  }
  for (const EventPtr& e : batch.events) {
    if (e->seq <= last_sent_) continue;
    out += sse_event(e->seq, e->type, e->data);
    last_sent_ = e->seq;
  }
  return out;
}

}  // namespace punctual::dashboard
