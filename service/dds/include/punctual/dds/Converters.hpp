#pragma once
/// Conversions between the plain messages (punctual/core/Messages.hpp) and the generated
/// IDL types (idl/Punctual.idl, namespace punctual::msg).
///
/// to_idl() throws std::invalid_argument naming the field ("TaskStarted.task_id") when a
/// string or a sequence is longer than its IDL bound (see Names.hpp) or a count does not
/// fit its wire type; the generated types would otherwise truncate silently.
/// from_idl() throws std::invalid_argument for an enumerator the plain types do not know
/// (a sample from a newer or foreign writer).

#include <punctual/core/Messages.hpp>
#include <punctual/idl/Punctual.h>

namespace punctual::dds {

/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::TaskStarted to_idl(const TaskStarted& event);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::TaskProgress to_idl(const TaskProgress& event);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::GoalReached to_idl(const GoalReached& event);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::TaskFinished to_idl(const TaskFinished& event);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::Prediction to_idl(const PredictionMessage& message);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::Outcome to_idl(const OutcomeMessage& message);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::EnvironmentSummary to_idl(const EnvironmentSummary& summary);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::AuxiliaryCommand to_idl(const AuxiliaryCommand& command);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::EstimateRequest to_idl(const EstimateRequest& request);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::EstimateReply to_idl(const EstimateReply& reply);
/// Plain -> wire; throws std::invalid_argument on a bound violation.
msg::EarlyWarning to_idl(const EarlyWarningMessage& message);
/// Plain -> wire; throws std::invalid_argument on a bound violation. NaN times pass as NaN.
msg::TaskAccepted to_idl(const TaskAcceptedMessage& message);

/// Wire -> plain; throws std::invalid_argument on an unknown enumerator.
TaskStarted from_idl(const msg::TaskStarted& event);
/// Wire -> plain; throws std::invalid_argument on an unknown enumerator.
TaskProgress from_idl(const msg::TaskProgress& event);
/// Wire -> plain.
GoalReached from_idl(const msg::GoalReached& event);
/// Wire -> plain; throws std::invalid_argument on an unknown enumerator.
TaskFinished from_idl(const msg::TaskFinished& event);
/// Wire -> plain; throws std::invalid_argument on an unknown enumerator.
PredictionMessage from_idl(const msg::Prediction& message);
/// Wire -> plain; throws std::invalid_argument on an unknown enumerator.
OutcomeMessage from_idl(const msg::Outcome& message);
/// Wire -> plain.
EnvironmentSummary from_idl(const msg::EnvironmentSummary& summary);
/// Wire -> plain; throws std::invalid_argument on an unknown enumerator.
AuxiliaryCommand from_idl(const msg::AuxiliaryCommand& command);
/// Wire -> plain.
EstimateRequest from_idl(const msg::EstimateRequest& request);
/// Wire -> plain.
EstimateReply from_idl(const msg::EstimateReply& reply);
/// Wire -> plain; throws std::invalid_argument on an unknown enumerator.
EarlyWarningMessage from_idl(const msg::EarlyWarning& message);
/// Wire -> plain; throws std::invalid_argument on an unknown enumerator. NaN times stay NaN.
TaskAcceptedMessage from_idl(const msg::TaskAccepted& message);

}  // namespace punctual::dds
