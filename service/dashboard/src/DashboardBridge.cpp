#include <punctual/dashboard/DashboardBridge.hpp>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

namespace punctual::dashboard {

class DashboardBridge::Impl {
 public:
  Impl(Dashboard& d, const DdsConfig& dds)
      : participant_(dds),
        dispatcher_(DeliveryMode::DispatchThread,
                    [&d](const std::string& what) { d.on_rejected("dashboard: " + what); }),
        output_(participant_, callbacks(d), dispatcher_,
                [&d](const std::string& why) { d.on_rejected(why); }),
        progress_(participant_, [&d](const TaskProgress& m) { d.on_progress(m); }, dispatcher_,
                  [&d](const std::string& why) { d.on_rejected(why); }) {}

  ~Impl() { dispatcher_.stop(); }

 private:
  static ServiceOutputCallbacks callbacks(Dashboard& d) {
    ServiceOutputCallbacks c;
    c.on_prediction = [&d](const PredictionMessage& m) { d.on_prediction(m); };
    c.on_outcome = [&d](const OutcomeMessage& m) { d.on_outcome(m); };
    c.on_summary = [&d](const EnvironmentSummary& s) { d.on_summary(s); };
    c.on_early_warning = [&d](const EarlyWarningMessage& m) { d.on_early_warning(m); };
    c.on_task_accepted = [&d](const TaskAcceptedMessage& m) { d.on_task_accepted(m); };
    return c;
  }

  // Declared in construction order; destroyed in reverse (readers before the participant).
  DdsParticipant participant_;
  DdsDispatcher dispatcher_;
  DdsServiceOutputReader output_;
  DdsProgressReader progress_;
};

DashboardBridge::DashboardBridge(Dashboard& dashboard, const DdsConfig& dds)
    : impl_(std::make_unique<Impl>(dashboard, dds)) {}

DashboardBridge::~DashboardBridge() = default;

}  // namespace punctual::dashboard
