#include <punctual/dds/Converters.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include <punctual/core/Predictors.hpp>
#include <punctual/dds/Names.hpp>

namespace punctual::dds {
namespace {

// The IDL's strings are unbounded so that a reader sees a sample's real length (a bounded
// string is cut silently by the generated code); the wire limit is checked here, on both
// sides, naming the field.
void check_string(const std::string& value, const char* field, std::size_t limit) {
  if (value.size() > limit) {
    throw std::invalid_argument(std::string(field) + ": " + std::to_string(value.size()) +
                                " characters, the wire limit is " + std::to_string(limit));
  }
  if (value.find('\0') != std::string::npos) {
    throw std::invalid_argument(std::string(field) + ": contains a NUL character");
  }
}

void put_string(std::string& out, const std::string& in, const char* field,
                std::size_t limit = kMaxIdLength) {
  check_string(in, field, limit);
  out = in;
}

std::string get_string(const std::string& in, const std::string& field,
                       std::size_t limit = kMaxIdLength) {
  check_string(in, field.c_str(), limit);
  return in;
}

void check_length(std::size_t size, std::size_t bound, const char* field) {
  if (size > bound) {
    throw std::invalid_argument(std::string(field) + ": " + std::to_string(size) +
                                " elements, the wire limit is " + std::to_string(bound));
  }
}

std::uint32_t to_u32(std::size_t value, const char* field) {
  if (value > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument(std::string(field) + ": " + std::to_string(value) +
                                " does not fit in 32 bits");
  }
  return static_cast<std::uint32_t>(value);
}

[[noreturn]] void bad_enum(const char* field, std::uint32_t value) {
  throw std::invalid_argument(std::string(field) + ": unknown enumerator " +
                              std::to_string(value));
}

msg::Point to_idl_point(const Point& p) {
  msg::Point out;
  out.x_m(p.x_m);
  out.y_m(p.y_m);
  return out;
}

Point from_idl_point(const msg::Point& p) { return Point{p.x_m(), p.y_m()}; }

// A station given by name only travels with NaN coordinates (idl/README.md), so that it
// is never taken for a station at the map origin.
constexpr double kNoCoordinate = std::numeric_limits<double>::quiet_NaN();

msg::Station to_idl_station(const Station& s, const char* field) {
  msg::Station out;
  put_string(out.name(), s.name, field);
  out.position(s.has_position ? to_idl_point(s.position)
                              : to_idl_point(Point{kNoCoordinate, kNoCoordinate}));
  return out;
}

Station from_idl_station(const msg::Station& s, const std::string& field) {
  Station out;
  out.name = get_string(s.name(), field);
  const Point p = from_idl_point(s.position());
  if (std::isnan(p.x_m) && std::isnan(p.y_m)) {
    // Name only (a station without a name either is refused by the input checks).
    out.has_position = false;
  } else {
    out.position = p;
  }
  return out;
}

msg::RouteKey to_idl_route(const RouteKey& r, const std::string& owner) {
  msg::RouteKey out;
  put_string(out.environment(), r.environment, (owner + ".route.environment").c_str());
  out.home_station(to_idl_station(r.home, (owner + ".route.home.name").c_str()));
  out.goal_station(to_idl_station(r.goal, (owner + ".route.goal.name").c_str()));
  put_string(out.obstacle_signature(), r.obstacle_signature,
             (owner + ".route.obstacle_signature").c_str(), kMaxSignatureLength);
  return out;
}

RouteKey from_idl_route(const msg::RouteKey& r, const std::string& owner) {
  RouteKey out;
  out.environment = get_string(r.environment(), owner + ".route.environment");
  out.home = from_idl_station(r.home_station(), owner + ".route.home.name");
  out.goal = from_idl_station(r.goal_station(), owner + ".route.goal.name");
  out.obstacle_signature = get_string(r.obstacle_signature(), owner + ".route.obstacle_signature",
                                      kMaxSignatureLength);
  return out;
}

msg::Leg to_idl_leg(Leg leg) {
  switch (leg) {
    case Leg::Outbound: return msg::LEG_OUTBOUND;
    case Leg::AtGoal: return msg::LEG_AT_GOAL;
    case Leg::Return: return msg::LEG_RETURN;
    case Leg::Done: return msg::LEG_DONE;
  }
  bad_enum("leg", static_cast<std::uint32_t>(leg));
}

Leg from_idl_leg(msg::Leg leg, const char* field) {
  switch (leg) {
    case msg::LEG_OUTBOUND: return Leg::Outbound;
    case msg::LEG_AT_GOAL: return Leg::AtGoal;
    case msg::LEG_RETURN: return Leg::Return;
    case msg::LEG_DONE: return Leg::Done;
  }
  bad_enum(field, static_cast<std::uint32_t>(leg));
}

msg::EndReason to_idl_end(EndReason end) {
  switch (end) {
    case EndReason::Completed: return msg::END_COMPLETED;
    case EndReason::Cancelled: return msg::END_CANCELLED;
    case EndReason::Aborted: return msg::END_ABORTED;
    case EndReason::Abandoned: return msg::END_ABANDONED;
  }
  bad_enum("end", static_cast<std::uint32_t>(end));
}

EndReason from_idl_end(msg::EndReason end, const char* field) {
  switch (end) {
    case msg::END_COMPLETED: return EndReason::Completed;
    case msg::END_CANCELLED: return EndReason::Cancelled;
    case msg::END_ABORTED: return EndReason::Aborted;
    case msg::END_ABANDONED: return EndReason::Abandoned;
  }
  bad_enum(field, static_cast<std::uint32_t>(end));
}

msg::Mode to_idl_mode(Mode mode) {
  switch (mode) {
    case Mode::Learning: return msg::MODE_LEARNING;
    case Mode::Prediction: return msg::MODE_PREDICTION;
  }
  bad_enum("mode", static_cast<std::uint32_t>(mode));
}

Mode from_idl_mode(msg::Mode mode, const char* field) {
  switch (mode) {
    case msg::MODE_LEARNING: return Mode::Learning;
    case msg::MODE_PREDICTION: return Mode::Prediction;
  }
  bad_enum(field, static_cast<std::uint32_t>(mode));
}

msg::Verdict to_idl_verdict(Verdict verdict) {
  switch (verdict) {
    case Verdict::Unknown: return msg::VERDICT_UNKNOWN;
    case Verdict::Meet: return msg::VERDICT_MEET;
    case Verdict::Miss: return msg::VERDICT_MISS;
  }
  bad_enum("verdict", static_cast<std::uint32_t>(verdict));
}

Verdict from_idl_verdict(msg::Verdict verdict, const char* field) {
  switch (verdict) {
    case msg::VERDICT_UNKNOWN: return Verdict::Unknown;
    case msg::VERDICT_MEET: return Verdict::Meet;
    case msg::VERDICT_MISS: return Verdict::Miss;
  }
  bad_enum(field, static_cast<std::uint32_t>(verdict));
}

msg::CriterionKind to_idl_criterion(CriterionKind kind) {
  switch (kind) {
    case CriterionKind::None: return msg::CRITERION_NONE;
    case CriterionKind::LatestN: return msg::CRITERION_LATEST_N;
    case CriterionKind::All: return msg::CRITERION_ALL;
    case CriterionKind::TimeWindow: return msg::CRITERION_TIME_WINDOW;
  }
  bad_enum("criterion", static_cast<std::uint32_t>(kind));
}

CriterionKind from_idl_criterion(msg::CriterionKind kind, const char* field) {
  switch (kind) {
    case msg::CRITERION_NONE: return CriterionKind::None;
    case msg::CRITERION_LATEST_N: return CriterionKind::LatestN;
    case msg::CRITERION_ALL: return CriterionKind::All;
    case msg::CRITERION_TIME_WINDOW: return CriterionKind::TimeWindow;
  }
  bad_enum(field, static_cast<std::uint32_t>(kind));
}

msg::MajorityClass to_idl_majority(MajorityClass c) {
  switch (c) {
    case MajorityClass::Empty: return msg::MAJORITY_EMPTY;
    case MajorityClass::Same: return msg::MAJORITY_SAME;
    case MajorityClass::More: return msg::MAJORITY_MORE;
    case MajorityClass::Fewer: return msg::MAJORITY_FEWER;
    case MajorityClass::Tie: return msg::MAJORITY_TIE;
  }
  bad_enum("auxiliary_class", static_cast<std::uint32_t>(c));
}

msg::PredictorKind to_idl_predictor(std::uint8_t kind) {
  switch (kind) {
    case static_cast<std::uint8_t>(PredictorKind::PaperFormula): return msg::PREDICTOR_PAPER;
    case static_cast<std::uint8_t>(PredictorKind::MissProbability):
      return msg::PREDICTOR_PROBABILITY;
    default: break;
  }
  bad_enum("Prediction.predictor", kind);
}

std::uint8_t from_idl_predictor(msg::PredictorKind kind, const char* field) {
  switch (kind) {
    case msg::PREDICTOR_PAPER: return static_cast<std::uint8_t>(PredictorKind::PaperFormula);
    case msg::PREDICTOR_PROBABILITY:
      return static_cast<std::uint8_t>(PredictorKind::MissProbability);
  }
  bad_enum(field, static_cast<std::uint32_t>(kind));
}

MajorityClass from_idl_majority(msg::MajorityClass c, const char* field) {
  switch (c) {
    case msg::MAJORITY_EMPTY: return MajorityClass::Empty;
    case msg::MAJORITY_SAME: return MajorityClass::Same;
    case msg::MAJORITY_MORE: return MajorityClass::More;
    case msg::MAJORITY_FEWER: return MajorityClass::Fewer;
    case msg::MAJORITY_TIE: return MajorityClass::Tie;
  }
  bad_enum(field, static_cast<std::uint32_t>(c));
}

}  // namespace

// ---- agent events ----------------------------------------------------------------------

msg::TaskStarted to_idl(const TaskStarted& event) {
  msg::TaskStarted out;
  put_string(out.robot_id(), event.robot_id, "TaskStarted.robot_id");
  put_string(out.task_id(), event.task_id, "TaskStarted.task_id");
  out.route(to_idl_route(event.route, "TaskStarted"));
  check_length(event.known_obstacles.size(), kMaxKnownObstacles, "TaskStarted.known_obstacles");
  out.known_obstacles().reserve(event.known_obstacles.size());
  for (const Point& p : event.known_obstacles) out.known_obstacles().push_back(to_idl_point(p));
  out.deadline_s(event.deadline_s);
  out.started_at_s(event.started_at_s);
  return out;
}

TaskStarted from_idl(const msg::TaskStarted& event) {
  TaskStarted out;
  out.robot_id = get_string(event.robot_id(), "TaskStarted.robot_id");
  out.task_id = get_string(event.task_id(), "TaskStarted.task_id");
  out.route = from_idl_route(event.route(), "TaskStarted");
  check_length(event.known_obstacles().size(), kMaxKnownObstacles, "TaskStarted.known_obstacles");
  out.known_obstacles.reserve(event.known_obstacles().size());
  for (const msg::Point& p : event.known_obstacles()) out.known_obstacles.push_back(from_idl_point(p));
  out.deadline_s = event.deadline_s();
  out.started_at_s = event.started_at_s();
  return out;
}

msg::TaskProgress to_idl(const TaskProgress& event) {
  msg::TaskProgress out;
  put_string(out.robot_id(), event.robot_id, "TaskProgress.robot_id");
  put_string(out.task_id(), event.task_id, "TaskProgress.task_id");
  out.pose(to_idl_point(event.pose));
  out.heading_rad(event.heading_rad);
  out.velocity_mps(event.velocity_mps);
  out.leg(to_idl_leg(event.leg));
  out.elapsed_s(event.elapsed_s);
  out.leg_progress(event.leg_progress);
  check_length(event.obstacles.size(), kMaxUnknownObstacles, "TaskProgress.obstacles");
  out.obstacles().reserve(event.obstacles.size());
  for (const UnknownObstacle& o : event.obstacles) {
    msg::UnknownObstacle w;
    w.id(o.id);
    w.moving(o.moving);
    w.leg(to_idl_leg(o.leg));
    w.position(to_idl_point(o.position));
    w.avoidance_time_s(o.avoidance_time_s);
    out.obstacles().push_back(w);
  }
  return out;
}

TaskProgress from_idl(const msg::TaskProgress& event) {
  TaskProgress out;
  out.robot_id = get_string(event.robot_id(), "TaskProgress.robot_id");
  out.task_id = get_string(event.task_id(), "TaskProgress.task_id");
  out.pose = from_idl_point(event.pose());
  out.heading_rad = event.heading_rad();
  out.velocity_mps = event.velocity_mps();
  out.leg = from_idl_leg(event.leg(), "TaskProgress.leg");
  out.elapsed_s = event.elapsed_s();
  out.leg_progress = event.leg_progress();
  check_length(event.obstacles().size(), kMaxUnknownObstacles, "TaskProgress.obstacles");
  out.obstacles.reserve(event.obstacles().size());
  for (const msg::UnknownObstacle& w : event.obstacles()) {
    UnknownObstacle o;
    o.id = w.id();
    o.moving = w.moving();
    o.leg = from_idl_leg(w.leg(), "TaskProgress.obstacles.leg");
    o.position = from_idl_point(w.position());
    o.avoidance_time_s = w.avoidance_time_s();
    out.obstacles.push_back(o);
  }
  return out;
}

msg::GoalReached to_idl(const GoalReached& event) {
  msg::GoalReached out;
  put_string(out.robot_id(), event.robot_id, "GoalReached.robot_id");
  put_string(out.task_id(), event.task_id, "GoalReached.task_id");
  out.cet_s(event.cet_s);
  out.fixed_unknown_outbound(event.fixed_unknown_outbound);
  out.moving_unknown_outbound(event.moving_unknown_outbound);
  out.fixed_avoidance_outbound_s(event.fixed_avoidance_outbound_s);
  out.moving_avoidance_outbound_s(event.moving_avoidance_outbound_s);
  out.mean_velocity_outbound_mps(event.mean_velocity_outbound_mps);
  return out;
}

GoalReached from_idl(const msg::GoalReached& event) {
  GoalReached out;
  out.robot_id = get_string(event.robot_id(), "GoalReached.robot_id");
  out.task_id = get_string(event.task_id(), "GoalReached.task_id");
  out.cet_s = event.cet_s();
  out.fixed_unknown_outbound = event.fixed_unknown_outbound();
  out.moving_unknown_outbound = event.moving_unknown_outbound();
  out.fixed_avoidance_outbound_s = event.fixed_avoidance_outbound_s();
  out.moving_avoidance_outbound_s = event.moving_avoidance_outbound_s();
  out.mean_velocity_outbound_mps = event.mean_velocity_outbound_mps();
  return out;
}

msg::TaskFinished to_idl(const TaskFinished& event) {
  msg::TaskFinished out;
  put_string(out.robot_id(), event.robot_id, "TaskFinished.robot_id");
  put_string(out.task_id(), event.task_id, "TaskFinished.task_id");
  out.partial_time_s(event.partial_time_s);
  out.total_time_s(event.total_time_s);
  out.fixed_unknown_outbound(event.fixed_unknown_outbound);
  out.fixed_unknown_return(event.fixed_unknown_return);
  out.moving_unknown_outbound(event.moving_unknown_outbound);
  out.moving_unknown_return(event.moving_unknown_return);
  out.mean_velocity_mps(event.mean_velocity_mps);
  out.end(to_idl_end(event.end));
  return out;
}

TaskFinished from_idl(const msg::TaskFinished& event) {
  TaskFinished out;
  out.robot_id = get_string(event.robot_id(), "TaskFinished.robot_id");
  out.task_id = get_string(event.task_id(), "TaskFinished.task_id");
  out.partial_time_s = event.partial_time_s();
  out.total_time_s = event.total_time_s();
  out.fixed_unknown_outbound = event.fixed_unknown_outbound();
  out.fixed_unknown_return = event.fixed_unknown_return();
  out.moving_unknown_outbound = event.moving_unknown_outbound();
  out.moving_unknown_return = event.moving_unknown_return();
  out.mean_velocity_mps = event.mean_velocity_mps();
  out.end = from_idl_end(event.end(), "TaskFinished.end");
  return out;
}

// ---- service output --------------------------------------------------------------------

msg::Prediction to_idl(const PredictionMessage& message) {
  msg::Prediction out;
  put_string(out.robot_id(), message.robot_id, "Prediction.robot_id");
  put_string(out.task_id(), message.task_id, "Prediction.task_id");
  put_string(out.environment(), message.environment, "Prediction.environment");
  const Prediction& p = message.prediction;
  out.mode(to_idl_mode(p.mode));
  out.verdict(to_idl_verdict(p.verdict));
  out.history_count(to_u32(p.history_count, "Prediction.history_count"));
  out.min_history(to_u32(p.min_history, "Prediction.min_history"));
  out.deadline_s(p.deadline_s);
  out.cet_s(p.cet_s);
  out.pat_s(p.pat_s);
  out.tat_s(p.tat_s);
  out.tafo_s(p.tafo_s);
  out.tafo_formula_s(p.tafo_formula_s);
  out.tmo_s(p.tmo_s);
  out.auxiliary_correction_s(p.auxiliary_correction_s);
  out.criterion(to_idl_criterion(p.criterion));
  out.auxiliary_class(to_idl_majority(p.auxiliary_class));
  out.auxiliary_count(to_u32(p.auxiliary_count, "Prediction.auxiliary_count"));
  out.reduced(p.reduced);
  out.remaining_s(p.remaining_s);
  out.estimated_return_s(p.estimated_return_s);
  out.estimated_return_base_s(p.estimated_return_base_s);
  out.slack_s(p.slack_s);
  out.made_at_s(message.made_at_s);
  out.formula_verdict(to_idl_verdict(p.formula_verdict));
  out.predictor(to_idl_predictor(p.predictor));
  out.miss_probability(p.miss_probability);
  return out;
}

PredictionMessage from_idl(const msg::Prediction& message) {
  PredictionMessage out;
  out.robot_id = get_string(message.robot_id(), "Prediction.robot_id");
  out.task_id = get_string(message.task_id(), "Prediction.task_id");
  out.environment = get_string(message.environment(), "Prediction.environment");
  Prediction& p = out.prediction;
  p.mode = from_idl_mode(message.mode(), "Prediction.mode");
  p.verdict = from_idl_verdict(message.verdict(), "Prediction.verdict");
  p.history_count = message.history_count();
  p.min_history = message.min_history();
  p.deadline_s = message.deadline_s();
  p.cet_s = message.cet_s();
  p.pat_s = message.pat_s();
  p.tat_s = message.tat_s();
  p.tafo_s = message.tafo_s();
  p.tafo_formula_s = message.tafo_formula_s();
  p.tmo_s = message.tmo_s();
  p.auxiliary_correction_s = message.auxiliary_correction_s();
  p.criterion = from_idl_criterion(message.criterion(), "Prediction.criterion");
  p.auxiliary_class = from_idl_majority(message.auxiliary_class(), "Prediction.auxiliary_class");
  p.auxiliary_count = message.auxiliary_count();
  p.reduced = message.reduced();
  p.remaining_s = message.remaining_s();
  p.estimated_return_s = message.estimated_return_s();
  p.estimated_return_base_s = message.estimated_return_base_s();
  p.slack_s = message.slack_s();
  out.made_at_s = message.made_at_s();
  p.formula_verdict = from_idl_verdict(message.formula_verdict(), "Prediction.formula_verdict");
  p.predictor = from_idl_predictor(message.predictor(), "Prediction.predictor");
  p.miss_probability = message.miss_probability();
  return out;
}

msg::EarlyWarning to_idl(const EarlyWarningMessage& message) {
  msg::EarlyWarning out;
  put_string(out.robot_id(), message.robot_id, "EarlyWarning.robot_id");
  put_string(out.task_id(), message.task_id, "EarlyWarning.task_id");
  put_string(out.environment(), message.environment, "EarlyWarning.environment");
  out.leg(to_idl_leg(message.leg));
  out.elapsed_s(message.elapsed_s);
  out.deadline_s(message.deadline_s);
  out.miss_probability(message.miss_probability);
  out.expected_total_s(message.expected_total_s);
  out.sigma_s(message.sigma_s);
  out.warning(message.warning);
  out.history_count(to_u32(message.history_count, "EarlyWarning.history_count"));
  return out;
}

EarlyWarningMessage from_idl(const msg::EarlyWarning& message) {
  EarlyWarningMessage out;
  out.robot_id = get_string(message.robot_id(), "EarlyWarning.robot_id");
  out.task_id = get_string(message.task_id(), "EarlyWarning.task_id");
  out.environment = get_string(message.environment(), "EarlyWarning.environment");
  out.leg = from_idl_leg(message.leg(), "EarlyWarning.leg");
  out.elapsed_s = message.elapsed_s();
  out.deadline_s = message.deadline_s();
  out.miss_probability = message.miss_probability();
  out.expected_total_s = message.expected_total_s();
  out.sigma_s = message.sigma_s();
  out.warning = message.warning();
  out.history_count = message.history_count();
  return out;
}

msg::TaskAccepted to_idl(const TaskAcceptedMessage& message) {
  msg::TaskAccepted out;
  put_string(out.robot_id(), message.robot_id, "TaskAccepted.robot_id");
  put_string(out.task_id(), message.task_id, "TaskAccepted.task_id");
  put_string(out.environment(), message.environment, "TaskAccepted.environment");
  out.mode(to_idl_mode(message.mode));
  out.history_count(to_u32(message.history_count, "TaskAccepted.history_count"));
  out.min_history(to_u32(message.min_history, "TaskAccepted.min_history"));
  out.pat_s(message.pat_s);
  out.tat_s(message.tat_s);
  out.deadline_s(message.deadline_s);
  out.expected_total_s(message.expected_total_s);
  out.auxiliary_count(to_u32(message.auxiliary_count, "TaskAccepted.auxiliary_count"));
  out.criterion(to_idl_criterion(message.criterion));
  out.accepted_at_s(message.accepted_at_s);
  return out;
}

TaskAcceptedMessage from_idl(const msg::TaskAccepted& message) {
  TaskAcceptedMessage out;
  out.robot_id = get_string(message.robot_id(), "TaskAccepted.robot_id");
  out.task_id = get_string(message.task_id(), "TaskAccepted.task_id");
  out.environment = get_string(message.environment(), "TaskAccepted.environment");
  out.mode = from_idl_mode(message.mode(), "TaskAccepted.mode");
  out.history_count = message.history_count();
  out.min_history = message.min_history();
  out.pat_s = message.pat_s();
  out.tat_s = message.tat_s();
  out.deadline_s = message.deadline_s();
  out.expected_total_s = message.expected_total_s();
  out.auxiliary_count = message.auxiliary_count();
  out.criterion = from_idl_criterion(message.criterion(), "TaskAccepted.criterion");
  out.accepted_at_s = message.accepted_at_s();
  return out;
}

msg::Outcome to_idl(const OutcomeMessage& message) {
  msg::Outcome out;
  put_string(out.robot_id(), message.robot_id, "Outcome.robot_id");
  put_string(out.task_id(), message.task_id, "Outcome.task_id");
  put_string(out.environment(), message.environment, "Outcome.environment");
  out.mode(to_idl_mode(message.mode));
  out.verdict(to_idl_verdict(message.verdict));
  out.deadline_met(message.deadline_met);
  out.has_correctness(message.has_correctness);
  out.prediction_correct(message.prediction_correct);
  out.deadline_s(message.deadline_s);
  out.total_time_s(message.total_time_s);
  out.end(to_idl_end(message.end));
  out.entered_main_history(message.entered_main_history);
  out.entered_auxiliary_history(message.entered_auxiliary_history);
  return out;
}

OutcomeMessage from_idl(const msg::Outcome& message) {
  OutcomeMessage out;
  out.robot_id = get_string(message.robot_id(), "Outcome.robot_id");
  out.task_id = get_string(message.task_id(), "Outcome.task_id");
  out.environment = get_string(message.environment(), "Outcome.environment");
  out.mode = from_idl_mode(message.mode(), "Outcome.mode");
  out.verdict = from_idl_verdict(message.verdict(), "Outcome.verdict");
  out.deadline_met = message.deadline_met();
  out.has_correctness = message.has_correctness();
  out.prediction_correct = message.prediction_correct();
  out.deadline_s = message.deadline_s();
  out.total_time_s = message.total_time_s();
  out.end = from_idl_end(message.end(), "Outcome.end");
  out.entered_main_history = message.entered_main_history();
  out.entered_auxiliary_history = message.entered_auxiliary_history();
  return out;
}

msg::EnvironmentSummary to_idl(const EnvironmentSummary& summary) {
  msg::EnvironmentSummary out;
  put_string(out.environment(), summary.environment, "EnvironmentSummary.environment");
  out.tasks_started(summary.tasks_started);
  out.tasks_finished(summary.tasks_finished);
  out.predictions(summary.predictions);
  out.learning(summary.learning);
  out.judged(summary.judged);
  out.correct(summary.correct);
  out.correct_rate(summary.correct_rate);
  out.rejected_messages(summary.rejected_messages);
  out.abandoned(summary.abandoned);
  return out;
}

EnvironmentSummary from_idl(const msg::EnvironmentSummary& summary) {
  EnvironmentSummary out;
  out.environment = get_string(summary.environment(), "EnvironmentSummary.environment");
  out.tasks_started = summary.tasks_started();
  out.tasks_finished = summary.tasks_finished();
  out.predictions = summary.predictions();
  out.learning = summary.learning();
  out.judged = summary.judged();
  out.correct = summary.correct();
  out.correct_rate = summary.correct_rate();
  out.rejected_messages = summary.rejected_messages();
  out.abandoned = summary.abandoned();
  return out;
}

// ---- commands --------------------------------------------------------------------------

msg::AuxiliaryCommand to_idl(const AuxiliaryCommand& command) {
  msg::AuxiliaryCommand out;
  put_string(out.environment(), command.environment, "AuxiliaryCommand.environment");
  out.enabled(command.enabled);
  msg::AuxiliaryCriterion c;
  c.kind(to_idl_criterion(command.criterion.kind));
  c.latest_n(command.criterion.latest_n);
  msg::TimeWindow w;
  w.start_minute(command.criterion.window.start_minute);
  w.end_minute(command.criterion.window.end_minute);
  w.weekday_mask(command.criterion.window.weekday_mask);
  w.month_mask(command.criterion.window.month_mask);
  c.window(w);
  out.criterion(c);
  return out;
}

AuxiliaryCommand from_idl(const msg::AuxiliaryCommand& command) {
  AuxiliaryCommand out;
  out.environment = get_string(command.environment(), "AuxiliaryCommand.environment");
  out.enabled = command.enabled();
  const msg::AuxiliaryCriterion& c = command.criterion();
  out.criterion.kind = from_idl_criterion(c.kind(), "AuxiliaryCommand.criterion.kind");
  out.criterion.latest_n = c.latest_n();
  out.criterion.window.start_minute = c.window().start_minute();
  out.criterion.window.end_minute = c.window().end_minute();
  out.criterion.window.weekday_mask = c.window().weekday_mask();
  out.criterion.window.month_mask = c.window().month_mask();
  return out;
}

msg::EstimateRequest to_idl(const EstimateRequest& request) {
  msg::EstimateRequest out;
  put_string(out.request_id(), request.request_id, "EstimateRequest.request_id");
  out.route(to_idl_route(request.route, "EstimateRequest"));
  return out;
}

EstimateRequest from_idl(const msg::EstimateRequest& request) {
  EstimateRequest out;
  out.request_id = get_string(request.request_id(), "EstimateRequest.request_id");
  out.route = from_idl_route(request.route(), "EstimateRequest");
  return out;
}

msg::EstimateReply to_idl(const EstimateReply& reply) {
  msg::EstimateReply out;
  put_string(out.request_id(), reply.request_id, "EstimateReply.request_id");
  out.route(to_idl_route(reply.route, "EstimateReply"));
  const RouteStatistics& s = reply.statistics;
  msg::RouteStatistics w;
  w.count(to_u32(s.count, "EstimateReply.statistics.count"));
  w.pat_s(s.pat_s);
  w.tat_s(s.tat_s);
  w.pt_stddev_s(s.pt_stddev_s);
  w.tt_stddev_s(s.tt_stddev_s);
  w.pt_min_s(s.pt_min_s);
  w.pt_max_s(s.pt_max_s);
  w.tt_min_s(s.tt_min_s);
  w.tt_max_s(s.tt_max_s);
  w.mean_velocity_mps(s.mean_velocity_mps);
  w.rt_stddev_s(s.rt_stddev_s);
  w.pt_rt_covariance_s2(s.pt_rt_covariance_s2);
  out.statistics(w);
  return out;
}

EstimateReply from_idl(const msg::EstimateReply& reply) {
  EstimateReply out;
  out.request_id = get_string(reply.request_id(), "EstimateReply.request_id");
  out.route = from_idl_route(reply.route(), "EstimateReply");
  const msg::RouteStatistics& w = reply.statistics();
  RouteStatistics& s = out.statistics;
  s.count = w.count();
  s.pat_s = w.pat_s();
  s.tat_s = w.tat_s();
  s.pt_stddev_s = w.pt_stddev_s();
  s.tt_stddev_s = w.tt_stddev_s();
  s.pt_min_s = w.pt_min_s();
  s.pt_max_s = w.pt_max_s();
  s.tt_min_s = w.tt_min_s();
  s.tt_max_s = w.tt_max_s();
  s.mean_velocity_mps = w.mean_velocity_mps();
  s.rt_stddev_s = w.rt_stddev_s();
  s.pt_rt_covariance_s2 = w.pt_rt_covariance_s2();
  return out;
}

}  // namespace punctual::dds
