#pragma once
/// The dashboard's DDS edge: subscribes to the service's predictions, early warnings,
/// task acceptances, outcomes and summaries (state topics TRANSIENT_LOCAL, KEEP_LAST 1 per
/// key, so a dashboard started late gets every robot's latest) and to the agents' progress,
/// and feeds a Dashboard through one dispatcher thread.

#include <memory>

#include <punctual/dashboard/Dashboard.hpp>
#include <punctual/dds/DdsParticipant.hpp>

namespace punctual::dashboard {

/// A DDS participant feeding `dashboard` from construction to destruction.
class DashboardBridge {
 public:
  /// Creates the participant and the readers; throws std::invalid_argument or
  /// std::runtime_error naming the field when the DDS settings are bad. `dashboard` must
  /// outlive this.
  DashboardBridge(Dashboard& dashboard, const DdsConfig& dds);
  /// Stops the deliveries, then deletes the readers and the participant.
  ~DashboardBridge();
  DashboardBridge(const DashboardBridge&) = delete;
  DashboardBridge& operator=(const DashboardBridge&) = delete;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace punctual::dashboard
