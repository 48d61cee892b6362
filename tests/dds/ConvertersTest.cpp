// Round trips plain -> IDL -> CDR bytes -> IDL -> plain for every message, and the bound
// checks of the converters.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <fastdds/rtps/common/SerializedPayload.h>

#include <punctual/core/Predictors.hpp>
#include <punctual/dds/Converters.hpp>
#include <punctual/dds/Names.hpp>
#include <punctual/idl/PunctualPubSubTypes.h>

#include "Equality.hpp"
#include "Samples.hpp"

namespace punctual {
namespace {

using namespace punctual::test;

// Serialises with the generated type support, as the DataWriter does (a payload of the
// sample's own size: the IDL's strings and sequences are unbounded), and back.
template <typename Support, typename Wire>
Wire through_cdr(Wire& wire) {
  Support support;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(support.getSerializedSizeProvider(&wire)());
  EXPECT_TRUE(support.serialize(&wire, &payload));
  Wire out;
  EXPECT_TRUE(support.deserialize(&payload, &out));
  return out;
}

template <typename Support, typename Plain>
Plain round_trip(const Plain& plain) {
  auto wire = dds::to_idl(plain);
  auto back = through_cdr<Support>(wire);
  return dds::from_idl(back);
}

TEST(Converters, TaskStartedRoundTrip) {
  const TaskStarted in = sample_task_started();
  expect_eq(in, round_trip<msg::TaskStartedPubSubType>(in));
}

TEST(Converters, ANameOnlyStationTravelsWithNaNCoordinates) {
  TaskStarted in = sample_task_started();
  in.route.home = station_by_name("dock-1");
  const msg::TaskStarted wire = dds::to_idl(in);
  EXPECT_TRUE(std::isnan(wire.route().home_station().position().x_m()));
  EXPECT_TRUE(std::isnan(wire.route().home_station().position().y_m()));
  EXPECT_EQ(wire.route().home_station().name(), "dock-1");
  const TaskStarted back = round_trip<msg::TaskStartedPubSubType>(in);
  EXPECT_FALSE(back.route.home.has_position);
  EXPECT_EQ(back.route.home.name, "dock-1");
  EXPECT_TRUE(back.route.goal.has_position);
  expect_eq(in, back);
  // A station at the origin keeps its coordinates.
  in.route.home = Station{"dock-1", Point{0.0, 0.0}};
  const TaskStarted origin = round_trip<msg::TaskStartedPubSubType>(in);
  EXPECT_TRUE(origin.route.home.has_position);
  EXPECT_EQ(origin.route.home.position.x_m, 0.0);
}

TEST(Converters, TaskProgressRoundTrip) {
  const TaskProgress in = sample_progress();
  expect_eq(in, round_trip<msg::TaskProgressPubSubType>(in));
}

TEST(Converters, GoalReachedRoundTrip) {
  const GoalReached in = sample_goal();
  expect_eq(in, round_trip<msg::GoalReachedPubSubType>(in));
}

TEST(Converters, TaskFinishedRoundTrip) {
  const TaskFinished in = sample_finished();
  expect_eq(in, round_trip<msg::TaskFinishedPubSubType>(in));
}

TEST(Converters, PredictionRoundTrip) {
  const PredictionMessage in = sample_prediction();
  expect_eq(in, round_trip<msg::PredictionPubSubType>(in));
}

TEST(Converters, OutcomeRoundTrip) {
  const OutcomeMessage in = sample_outcome();
  expect_eq(in, round_trip<msg::OutcomePubSubType>(in));
}

TEST(Converters, EnvironmentSummaryRoundTrip) {
  const EnvironmentSummary in = sample_summary();
  expect_eq(in, round_trip<msg::EnvironmentSummaryPubSubType>(in));
}

TEST(Converters, AuxiliaryCommandRoundTrip) {
  const AuxiliaryCommand in = sample_auxiliary();
  expect_eq(in, round_trip<msg::AuxiliaryCommandPubSubType>(in));
}

TEST(Converters, EstimateRequestRoundTrip) {
  const EstimateRequest in = sample_request();
  expect_eq(in, round_trip<msg::EstimateRequestPubSubType>(in));
}

TEST(Converters, EstimateReplyRoundTrip) {
  const EstimateReply in = sample_reply();
  expect_eq(in, round_trip<msg::EstimateReplyPubSubType>(in));
}

TEST(Converters, EveryEnumeratorRoundTrips) {
  for (Leg leg : {Leg::Outbound, Leg::AtGoal, Leg::Return, Leg::Done}) {
    TaskProgress in = sample_progress();
    in.leg = leg;
    in.obstacles[0].leg = leg;
    expect_eq(in, round_trip<msg::TaskProgressPubSubType>(in));
  }
  for (EndReason end :
       {EndReason::Completed, EndReason::Cancelled, EndReason::Aborted, EndReason::Abandoned}) {
    TaskFinished in = sample_finished();
    in.end = end;
    expect_eq(in, round_trip<msg::TaskFinishedPubSubType>(in));
  }
  for (Mode mode : {Mode::Learning, Mode::Prediction}) {
    for (Verdict verdict : {Verdict::Unknown, Verdict::Meet, Verdict::Miss}) {
      for (CriterionKind kind : {CriterionKind::None, CriterionKind::LatestN, CriterionKind::All,
                                 CriterionKind::TimeWindow}) {
        for (MajorityClass c : {MajorityClass::Empty, MajorityClass::Same, MajorityClass::More,
                                MajorityClass::Fewer, MajorityClass::Tie}) {
          PredictionMessage in = sample_prediction();
          in.prediction.mode = mode;
          in.prediction.verdict = verdict;
          in.prediction.criterion = kind;
          in.prediction.auxiliary_class = c;
          expect_eq(in, round_trip<msg::PredictionPubSubType>(in));
        }
      }
    }
  }
}

TEST(Converters, TheLargestSampleWithinTheWireLimitsRoundTrips) {
  TaskStarted in = sample_task_started(std::string(dds::kMaxIdLength, 'r'),
                                       std::string(dds::kMaxIdLength, 't'));
  in.route.environment = std::string(dds::kMaxNameLength, 'e');
  in.route.home.name = std::string(dds::kMaxNameLength, 'h');
  in.route.goal.name = std::string(dds::kMaxNameLength, 'g');
  in.route.obstacle_signature = std::string(dds::kMaxSignatureLength, 's');
  in.known_obstacles.assign(dds::kMaxKnownObstacles, Point{1.5, 2.5});
  expect_eq(in, round_trip<msg::TaskStartedPubSubType>(in));

  TaskProgress progress = sample_progress(std::string(dds::kMaxIdLength, 'r'));
  progress.obstacles.assign(dds::kMaxUnknownObstacles, progress.obstacles[0]);
  expect_eq(progress, round_trip<msg::TaskProgressPubSubType>(progress));
}

// Expects to_idl(value) to throw std::invalid_argument whose message names `field`.
template <typename Plain>
void expect_rejected(const Plain& value, const std::string& field) {
  try {
    (void)dds::to_idl(value);
    ADD_FAILURE() << "no exception for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(Converters, StringsOverTheBoundAreRejectedWithTheFieldName) {
  const std::string too_long(dds::kMaxIdLength + 1, 'x');
  TaskStarted started = sample_task_started();
  started.task_id = too_long;
  expect_rejected(started, "TaskStarted.task_id");
  started = sample_task_started(too_long);
  expect_rejected(started, "TaskStarted.robot_id");
  started = sample_task_started();
  started.route.home.name = std::string(dds::kMaxNameLength + 1, 'h');
  expect_rejected(started, "TaskStarted.route.home.name");
  started = sample_task_started();
  started.route.obstacle_signature = std::string(dds::kMaxSignatureLength + 1, 's');
  expect_rejected(started, "TaskStarted.route.obstacle_signature");

  PredictionMessage prediction = sample_prediction();
  prediction.environment = std::string(dds::kMaxNameLength + 1, 'e');
  expect_rejected(prediction, "Prediction.environment");
  EnvironmentSummary summary = sample_summary(std::string(dds::kMaxNameLength + 1, 'e'));
  expect_rejected(summary, "EnvironmentSummary.environment");
  EstimateRequest request = sample_request(too_long);
  expect_rejected(request, "EstimateRequest.request_id");
  AuxiliaryCommand command = sample_auxiliary(std::string(dds::kMaxNameLength + 1, 'e'));
  expect_rejected(command, "AuxiliaryCommand.environment");
  OutcomeMessage outcome = sample_outcome(too_long);
  expect_rejected(outcome, "Outcome.robot_id");
}

TEST(Converters, StringAtTheBoundIsAccepted) {
  GoalReached goal = sample_goal(std::string(dds::kMaxIdLength, 'r'));
  expect_eq(goal, round_trip<msg::GoalReachedPubSubType>(goal));
}

TEST(Converters, EmbeddedNulIsRejected) {
  TaskFinished finished = sample_finished(std::string("robot\0-7", 8));
  expect_rejected(finished, "TaskFinished.robot_id");
}

// What another vendor's writer may send over the limits arrives whole (the IDL is
// unbounded: nothing is cut), and from_idl rejects it naming the field, never truncating.
TEST(Converters, OverTheLimitFromTheWireIsRejectedNotCut) {
  auto rejected = [](auto wire, const std::string& text) {
    try {
      (void)dds::from_idl(wire);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  msg::TaskStarted started = dds::to_idl(sample_task_started());
  started.task_id(std::string(100, 'a'));
  msg::TaskStarted back = through_cdr<msg::TaskStartedPubSubType>(started);
  EXPECT_EQ(back.task_id().size(), 100u);
  rejected(back, "TaskStarted.task_id: 100 characters, the wire limit is 64");
  started = dds::to_idl(sample_task_started());
  started.route().obstacle_signature(std::string(33, 's'));
  rejected(started, "TaskStarted.route.obstacle_signature: 33 characters, the wire limit is 32");
  started = dds::to_idl(sample_task_started());
  started.route().goal_station().name(std::string(65, 'g'));
  rejected(started, "TaskStarted.route.goal.name: 65 characters");
  started = dds::to_idl(sample_task_started());
  started.known_obstacles().assign(300, msg::Point{});
  back = through_cdr<msg::TaskStartedPubSubType>(started);
  EXPECT_EQ(back.known_obstacles().size(), 300u);
  rejected(back, "TaskStarted.known_obstacles: 300 elements, the wire limit is 256");
  msg::TaskProgress progress = dds::to_idl(sample_progress());
  progress.obstacles().assign(129, progress.obstacles().at(0));
  rejected(progress, "TaskProgress.obstacles: 129 elements, the wire limit is 128");
  msg::TaskFinished finished = dds::to_idl(sample_finished());
  finished.robot_id(std::string(65, 'r'));
  rejected(finished, "TaskFinished.robot_id: 65 characters");
  msg::EstimateRequest request;
  request.request_id(std::string(70, 'q'));
  rejected(request, "EstimateRequest.request_id: 70 characters");
}

TEST(Converters, SequencesOverTheBoundAreRejected) {
  TaskStarted started = sample_task_started();
  started.known_obstacles.assign(dds::kMaxKnownObstacles + 1, Point{});
  expect_rejected(started, "TaskStarted.known_obstacles");
  TaskProgress progress = sample_progress();
  progress.obstacles.assign(dds::kMaxUnknownObstacles + 1, UnknownObstacle{});
  expect_rejected(progress, "TaskProgress.obstacles");
}

TEST(Converters, CountsOutsideTheWireTypeAreRejected) {
  PredictionMessage prediction = sample_prediction();
  prediction.prediction.history_count =
      static_cast<std::size_t>(std::numeric_limits<std::uint32_t>::max()) + 1;
  expect_rejected(prediction, "Prediction.history_count");
}

TEST(Converters, UnknownEnumeratorFromTheWireIsRejected) {
  msg::Prediction wire = dds::to_idl(sample_prediction());
  wire.verdict(static_cast<msg::Verdict>(7));
  EXPECT_THROW((void)dds::from_idl(wire), std::invalid_argument);
  msg::TaskFinished finished = dds::to_idl(sample_finished());
  finished.end(static_cast<msg::EndReason>(9));
  EXPECT_THROW((void)dds::from_idl(finished), std::invalid_argument);
}

TEST(Converters, TypeNamesMatchNames) {
  EXPECT_STREQ(msg::PredictionPubSubType().getName(), dds::kTypePrediction);
  EXPECT_STREQ(msg::TaskStartedPubSubType().getName(), dds::kTypeTaskStarted);
  EXPECT_STREQ(msg::TaskProgressPubSubType().getName(), dds::kTypeTaskProgress);
  EXPECT_STREQ(msg::GoalReachedPubSubType().getName(), dds::kTypeGoalReached);
  EXPECT_STREQ(msg::TaskFinishedPubSubType().getName(), dds::kTypeTaskFinished);
  EXPECT_STREQ(msg::OutcomePubSubType().getName(), dds::kTypeOutcome);
  EXPECT_STREQ(msg::EnvironmentSummaryPubSubType().getName(), dds::kTypeEnvironmentSummary);
  EXPECT_STREQ(msg::AuxiliaryCommandPubSubType().getName(), dds::kTypeAuxiliaryCommand);
  EXPECT_STREQ(msg::EstimateRequestPubSubType().getName(), dds::kTypeEstimateRequest);
  EXPECT_STREQ(msg::EstimateReplyPubSubType().getName(), dds::kTypeEstimateReply);
  EXPECT_STREQ(msg::EarlyWarningPubSubType().getName(), dds::kTypeEarlyWarning);
  EXPECT_STREQ(msg::TaskAcceptedPubSubType().getName(), dds::kTypeTaskAccepted);
}

// ---- the predictors beside the paper's formula ----------------------------------------

TEST(Converters, PredictionCarriesTheFormulaVerdictThePredictorAndPMiss) {
  PredictionMessage in = sample_prediction();
  in.prediction.verdict = Verdict::Miss;
  in.prediction.formula_verdict = Verdict::Meet;  // the probability predictor overruled it
  in.prediction.predictor = static_cast<std::uint8_t>(PredictorKind::MissProbability);
  in.prediction.miss_probability = 0.8125;
  const PredictionMessage out = round_trip<msg::PredictionPubSubType>(in);
  expect_eq(in, out);
  EXPECT_EQ(out.prediction.formula_verdict, Verdict::Meet);
  EXPECT_EQ(out.prediction.predictor, in.prediction.predictor);
  EXPECT_EQ(out.prediction.miss_probability, 0.8125);

  // The defaults: the formula decided, no P(miss).
  PredictionMessage defaults = sample_prediction();
  defaults.prediction.formula_verdict = Prediction{}.formula_verdict;
  defaults.prediction.predictor = Prediction{}.predictor;
  defaults.prediction.miss_probability = Prediction{}.miss_probability;
  const PredictionMessage plain = round_trip<msg::PredictionPubSubType>(defaults);
  EXPECT_EQ(plain.prediction.predictor, 0);
  EXPECT_EQ(plain.prediction.miss_probability, -1.0);
  EXPECT_EQ(plain.prediction.formula_verdict, Verdict::Unknown);

  for (Verdict v : {Verdict::Unknown, Verdict::Meet, Verdict::Miss}) {
    for (PredictorKind k : {PredictorKind::PaperFormula, PredictorKind::MissProbability}) {
      in.prediction.formula_verdict = v;
      in.prediction.predictor = static_cast<std::uint8_t>(k);
      const PredictionMessage back = round_trip<msg::PredictionPubSubType>(in);
      EXPECT_EQ(back.prediction.formula_verdict, v);
      EXPECT_EQ(back.prediction.predictor, static_cast<std::uint8_t>(k));
    }
  }
}

TEST(Converters, AnUnknownPredictorIsRejectedBothWays) {
  PredictionMessage in = sample_prediction();
  in.prediction.predictor = 9;
  expect_rejected(in, "Prediction.predictor");
  msg::Prediction wire = dds::to_idl(sample_prediction());
  wire.predictor(static_cast<msg::PredictorKind>(4));
  EXPECT_THROW((void)dds::from_idl(wire), std::invalid_argument);
  wire = dds::to_idl(sample_prediction());
  wire.formula_verdict(static_cast<msg::Verdict>(6));
  EXPECT_THROW((void)dds::from_idl(wire), std::invalid_argument);
}

EarlyWarningMessage sample_early_warning(const std::string& robot = "robot-7") {
  EarlyWarningMessage m;
  m.task_id = "task-1001";
  m.robot_id = robot;
  m.environment = "warehouse-a";
  m.leg = Leg::Return;
  m.elapsed_s = 98.25;
  m.deadline_s = 312.5;
  m.miss_probability = 0.625;
  m.expected_total_s = 318.75;
  m.sigma_s = 6.5;
  m.warning = true;
  m.history_count = 37;
  return m;
}

void expect_eq(const EarlyWarningMessage& a, const EarlyWarningMessage& b) {
  EXPECT_EQ(a.task_id, b.task_id);
  EXPECT_EQ(a.robot_id, b.robot_id);
  EXPECT_EQ(a.environment, b.environment);
  EXPECT_EQ(a.leg, b.leg);
  EXPECT_EQ(a.elapsed_s, b.elapsed_s);
  EXPECT_EQ(a.deadline_s, b.deadline_s);
  EXPECT_EQ(a.miss_probability, b.miss_probability);
  EXPECT_EQ(a.expected_total_s, b.expected_total_s);
  EXPECT_EQ(a.sigma_s, b.sigma_s);
  EXPECT_EQ(a.warning, b.warning);
  EXPECT_EQ(a.history_count, b.history_count);
}

TEST(Converters, EarlyWarningRoundTrip) {
  const EarlyWarningMessage in = sample_early_warning();
  expect_eq(in, round_trip<msg::EarlyWarningPubSubType>(in));
  for (Leg leg : {Leg::Outbound, Leg::AtGoal, Leg::Return, Leg::Done}) {
    EarlyWarningMessage l = sample_early_warning();
    l.leg = leg;
    l.warning = leg == Leg::AtGoal;
    expect_eq(l, round_trip<msg::EarlyWarningPubSubType>(l));
  }
  EarlyWarningMessage longest = sample_early_warning(std::string(dds::kMaxIdLength, 'r'));
  longest.task_id = std::string(dds::kMaxIdLength, 't');
  longest.environment = std::string(dds::kMaxNameLength, 'e');
  expect_eq(longest, round_trip<msg::EarlyWarningPubSubType>(longest));
}

TEST(Converters, EarlyWarningBoundsAreCheckedWithTheFieldName) {
  expect_rejected(sample_early_warning(std::string(dds::kMaxIdLength + 1, 'r')),
                  "EarlyWarning.robot_id");
  EarlyWarningMessage m = sample_early_warning();
  m.environment = std::string(dds::kMaxNameLength + 1, 'e');
  expect_rejected(m, "EarlyWarning.environment");
  m = sample_early_warning();
  m.history_count = static_cast<std::size_t>(std::numeric_limits<std::uint32_t>::max()) + 1;
  expect_rejected(m, "EarlyWarning.history_count");
  msg::EarlyWarning wire = dds::to_idl(sample_early_warning());
  wire.leg(static_cast<msg::Leg>(8));
  EXPECT_THROW((void)dds::from_idl(wire), std::invalid_argument);
}

// ---- the acknowledgement of a task ---------------------------------------------------

using test::expect_eq;  // beside the local EarlyWarning overload above, which hides it

TEST(Converters, TaskAcceptedRoundTrip) {
  const TaskAcceptedMessage in = sample_task_accepted();
  expect_eq(in, round_trip<msg::TaskAcceptedPubSubType>(in));
  for (Mode mode : {Mode::Learning, Mode::Prediction}) {
    for (CriterionKind kind : {CriterionKind::None, CriterionKind::LatestN, CriterionKind::All,
                               CriterionKind::TimeWindow}) {
      TaskAcceptedMessage m = sample_task_accepted();
      m.mode = mode;
      m.criterion = kind;
      expect_eq(m, round_trip<msg::TaskAcceptedPubSubType>(m));
    }
  }
  TaskAcceptedMessage longest = sample_task_accepted(std::string(dds::kMaxIdLength, 'r'),
                                                     std::string(dds::kMaxIdLength, 't'));
  longest.environment = std::string(dds::kMaxNameLength, 'e');
  expect_eq(longest, round_trip<msg::TaskAcceptedPubSubType>(longest));
}

TEST(Converters, TaskAcceptedOnARouteWithoutRecordsCarriesNaN) {
  const TaskAcceptedMessage in = sample_task_accepted_unknown_route();
  const TaskAcceptedMessage out = round_trip<msg::TaskAcceptedPubSubType>(in);
  expect_eq(in, out);
  EXPECT_TRUE(std::isnan(out.pat_s));
  EXPECT_TRUE(std::isnan(out.tat_s));
  EXPECT_TRUE(std::isnan(out.expected_total_s));
  EXPECT_EQ(out.deadline_s, in.deadline_s);  // known times stay numbers
  EXPECT_EQ(out.mode, Mode::Learning);
}

TEST(Converters, TaskAcceptedBoundsAreCheckedWithTheFieldName) {
  expect_rejected(sample_task_accepted(std::string(dds::kMaxIdLength + 1, 'r')),
                  "TaskAccepted.robot_id");
  expect_rejected(sample_task_accepted("robot-7", std::string(dds::kMaxIdLength + 1, 't')),
                  "TaskAccepted.task_id");
  TaskAcceptedMessage m = sample_task_accepted();
  m.environment = std::string(dds::kMaxNameLength + 1, 'e');
  expect_rejected(m, "TaskAccepted.environment");
  const std::size_t too_many =
      static_cast<std::size_t>(std::numeric_limits<std::uint32_t>::max()) + 1;
  m = sample_task_accepted();
  m.history_count = too_many;
  expect_rejected(m, "TaskAccepted.history_count");
  m = sample_task_accepted();
  m.min_history = too_many;
  expect_rejected(m, "TaskAccepted.min_history");
  m = sample_task_accepted();
  m.auxiliary_count = too_many;
  expect_rejected(m, "TaskAccepted.auxiliary_count");
}

TEST(Converters, TaskAcceptedWithAnUnknownEnumeratorFromTheWireIsRejected) {
  msg::TaskAccepted wire = dds::to_idl(sample_task_accepted());
  wire.mode(static_cast<msg::Mode>(5));
  try {
    (void)dds::from_idl(wire);
    ADD_FAILURE() << "an unknown mode was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("TaskAccepted.mode"), std::string::npos) << e.what();
  }
  wire = dds::to_idl(sample_task_accepted());
  wire.criterion(static_cast<msg::CriterionKind>(11));
  try {
    (void)dds::from_idl(wire);
    ADD_FAILURE() << "an unknown criterion was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("TaskAccepted.criterion"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace punctual
