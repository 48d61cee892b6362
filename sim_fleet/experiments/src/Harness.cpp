#include <punctual/experiments/Harness.hpp>

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>

#include <spdlog/logger.h>
#include <spdlog/sinks/null_sink.h>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Predictors.hpp>
#include <punctual/core/Statistics.hpp>
#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/sim/Random.hpp>
#include <punctual/sim/Scenario.hpp>
#include <punctual/sim/Simulation.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

namespace punctual::experiments {
namespace {

const char* verdict_text(Verdict v) {
  switch (v) {
    case Verdict::Meet: return "meet";
    case Verdict::Miss: return "miss";
    case Verdict::Unknown: break;
  }
  return "";
}

/// What a re-simulated return leg reports to its parent through the pipe.
struct BranchResult {
  double total_time_s = 0.0;
  int completed = 0;
};

/// Keeps what the engine (or, over DDS, the service) publishes, by task. The full-stack link
/// calls it on its dispatcher thread.
class RecordingOutput final : public ServiceOutputSink {
 public:
  void publish_prediction(const PredictionMessage& m) override {
    std::lock_guard<std::mutex> lock(mutex_);
    predictions_[m.task_id] = m.prediction;
  }
  void publish_outcome(const OutcomeMessage& m) override {
    std::lock_guard<std::mutex> lock(mutex_);
    outcomes_[m.task_id] = m;
  }
  void publish_summary(const EnvironmentSummary& /*summary*/) override {}
  void publish_estimate(const EstimateReply& /*reply*/) override {}

  std::optional<Prediction> take_prediction(const std::string& id) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = predictions_.find(id);
    if (it == predictions_.end()) return std::nullopt;
    Prediction p = it->second;
    predictions_.erase(it);
    return p;
  }
  std::optional<OutcomeMessage> take_outcome(const std::string& id) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = outcomes_.find(id);
    if (it == outcomes_.end()) return std::nullopt;
    OutcomeMessage m = it->second;
    outcomes_.erase(it);
    return m;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, Prediction> predictions_;
  std::map<std::string, OutcomeMessage> outcomes_;
};

int minute_of(double tod_s) {
  const int m = static_cast<int>(std::floor(tod_s / 60.0));
  return ((m % 1440) + 1440) % 1440;
}

/// The scenario's period of the day (its activity table cut into segments) that contains
/// `tod_s`: the time window of the auxiliary mechanism's third criterion. Whole day when
/// the scenario has no activity periods.
TimeWindow period_window(const sim::Scenario& s, double tod_s) {
  std::vector<int> cuts;
  for (const sim::ActivityPeriod& p : s.activity) {
    cuts.push_back(minute_of(p.from_s));
    cuts.push_back(minute_of(p.to_s));
  }
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
  TimeWindow w;
  if (cuts.size() < 2) return w;  // start == end: the whole day
  const int m = minute_of(tod_s);
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    if (m >= cuts[i] && m < cuts[i + 1]) {
      w.start_minute = cuts[i];
      w.end_minute = cuts[i + 1];
      return w;
    }
  }
  w.start_minute = cuts.back();  // wraps over midnight to the first cut
  w.end_minute = cuts.front();
  return w;
}

/// The candidates of the auxiliary mechanism, in the order of the row's columns. The time
/// window entry stands for "the period of the day the task starts in" (see period_window).
struct Candidates {
  AuxiliaryCriterion latest5;
  AuxiliaryCriterion all;
  AuxiliaryCriterion window;  ///< identity for AutoAuxiliary; the window itself is per task
  Candidates() {
    latest5.kind = CriterionKind::LatestN;
    latest5.latest_n = 5;
    all.kind = CriterionKind::All;
    window.kind = CriterionKind::TimeWindow;
  }
};

// ---- the task source ------------------------------------------------------------------

class ExperimentSource final : public sim::TaskSource {
 public:
  ExperimentSource(const JobSpec& job, const sim::Scenario& scenario, HistoryStore& store,
                   const MatchingRule& rule, std::uint64_t seed)
      : job_(job), scenario_(scenario), store_(store), rule_(rule),
        rng_(sim::mix_seed(seed, sim::hash_name("experiment-deadlines"))),
        unit_rng_(sim::mix_seed(seed, sim::hash_name("experiment-fleet-robots"))) {
    for (const sim::RobotDef& r : scenario_.robots) {
      std::vector<const sim::RouteDef*> mine;
      for (const sim::RouteDef& route : scenario_.tasks.routes) {
        if (route.home == r.home) mine.push_back(&route);
      }
      if (!mine.empty()) {
        // One route per robot, so that each route gathers history quickly.
        const std::size_t index = goal_index_.size();
        goal_index_[r.name] = mine[index % mine.size()];
      }
    }
  }

  void set_engine(PredictionEngine* engine) { engine_ = engine; }

  std::optional<sim::TaskOrder> next_task(const std::string& robot, double t_s) override {
    auto route_it = goal_index_.find(robot);
    if (route_it == goal_index_.end()) return std::nullopt;
    const sim::RouteDef& route = *route_it->second;
    const RouteKey key = scenario_.route_key(route.home, route.goal);
    const std::optional<RouteStatistics> stats = store_.route_statistics(key, rule_);
    const std::size_t history = stats ? stats->count : 0;

    std::string phase;
    if (job_.run_for_s > 0.0) {
      if (t_s >= job_.run_for_s) {
        exhausted_ = true;
        return std::nullopt;
      }
      phase = "run";  // named at the end by the activity at the start
    } else if (learning(history)) {
      phase = "learning";
      ++learning_started_;
    } else {
      if (phase_index_ >= job_.phases.size()) {
        exhausted_ = true;
        return std::nullopt;
      }
      const PhaseSpec& ph = job_.phases[phase_index_];
      if (in_phase_ == 0 && ph.engine_auxiliary && engine_ != nullptr) {
        AuxiliaryCommand command;
        command.environment = scenario_.environment;
        command.enabled = ph.engine_auxiliary->enabled;
        command.criterion = ph.engine_auxiliary->criterion;
        engine_->on_auxiliary_command(command);
      }
      phase = ph.name;
      if (++in_phase_ >= ph.tasks) {
        ++phase_index_;
        in_phase_ = 0;
      }
    }

    const sim::DeadlinePolicy& policy = scenario_.tasks.deadline;
    double deadline = policy.kind == sim::DeadlinePolicy::Kind::Fixed ? policy.value_s : policy.fallback_s;
    if (stats && history >= std::max<std::size_t>(policy.min_history, 1)) {
      const double offset = job_.deadline_offset_max_s > job_.deadline_offset_min_s
                                ? rng_.uniform(job_.deadline_offset_min_s, job_.deadline_offset_max_s)
                                : job_.deadline_offset_min_s;
      deadline = std::max(1.0, stats->tat_s + offset);
    }
    sim::TaskOrder order;
    char id[48];
    std::snprintf(id, sizeof id, "-%06zu", started_ + 1);
    order.task_id = job_.name + "-" + robot + id;
    order.home = route.home;
    order.goal = route.goal;
    order.deadline_s = deadline;
    if (job_.fleet_robots > 0) {
      order.unit = static_cast<int>(unit_rng_.index(job_.fleet_robots));
      units_[order.task_id] = order.unit;
    }
    phases_[order.task_id] = {phase, static_cast<int>(started_)};
    ++started_;
    return order;
  }

  void on_event(sim::Redraw event, double t_s) override {
    if (sim_ == nullptr) return;
    if (hold_goal_events_ && event == sim::Redraw::GoalReached) {
      held_.push_back(t_s);  // drawn after the re-seed, so each re-simulation draws anew
      return;
    }
    sim_->on_event(event, t_s);
    if (event == sim::Redraw::TaskStart && job_.clear_return_obstacles) {
      // The paper's protocol: boxes are put on the way back after the goal and taken away
      // before the next task. Redrawing the goal_reached obstacles as at a time of day
      // outside their appear window (prepare_scenario checks this) draws them absent; the
      // clock stays the task start's, so that is when they are taken away.
      sim_->redraw_at_time_of_day(sim::Redraw::GoalReached, t_s, job_.clear_time_of_day_s);
    }
  }

  /// The simulation that redraw events are passed on to.
  void attach(sim::Simulation* s) { sim_ = s; }
  /// In a re-simulation child: goal-reached redraws wait for release_held().
  void hold_goal_events() { hold_goal_events_ = true; }
  /// Passes the held goal-reached redraws on (call between steps).
  void release_held() {
    hold_goal_events_ = false;
    for (double t : held_) sim_->on_event(sim::Redraw::GoalReached, t);
    held_.clear();
  }

  /// True once no more tasks will be started.
  bool exhausted() const { return exhausted_; }
  /// Tasks started so far.
  std::size_t started() const { return started_; }
  /// Phase label and trial index of a task.
  std::pair<std::string, int> phase_of(const std::string& task_id) const {
    auto it = phases_.find(task_id);
    return it == phases_.end() ? std::pair<std::string, int>{"learning", -1} : it->second;
  }
  /// The fleet robot that runs a task (JobSpec::fleet_robots); -1: the scenario's robot.
  int unit_of(const std::string& task_id) const {
    auto it = units_.find(task_id);
    return it == units_.end() ? -1 : it->second;
  }
  /// Tasks the run is expected to have (an estimate while learning by history size).
  std::size_t expected() const {
    std::size_t n = job_.learn_until_history > 0 ? std::max(job_.learn_until_history, learning_started_)
                                                 : job_.learn_tasks;
    for (const PhaseSpec& p : job_.phases) n += p.tasks;
    return n;
  }

 private:
  bool learning(std::size_t history) const {
    if (phase_index_ > 0 || in_phase_ > 0) return false;  // once predicting, always
    if (job_.learn_until_history > 0) {
      // A few learning runs may meet a spurious obstacle and not enter the history; cap the
      // learning phase so a run always ends.
      const std::size_t cap = 3 * job_.learn_until_history + 100;
      return history < job_.learn_until_history && learning_started_ < cap;
    }
    return learning_started_ < job_.learn_tasks;
  }

  const JobSpec& job_;
  const sim::Scenario& scenario_;
  HistoryStore& store_;
  MatchingRule rule_;
  sim::Rng rng_;
  sim::Rng unit_rng_;
  std::map<std::string, int> units_;
  PredictionEngine* engine_ = nullptr;
  sim::Simulation* sim_ = nullptr;
  bool hold_goal_events_ = false;
  std::vector<double> held_;
  std::map<std::string, const sim::RouteDef*> goal_index_;
  std::map<std::string, std::pair<std::string, int>> phases_;
  std::size_t started_ = 0;
  std::size_t learning_started_ = 0;
  std::size_t phase_index_ = 0;
  std::size_t in_phase_ = 0;
  bool exhausted_ = false;
};

// ---- the sink: engine plus every other predictor ------------------------------------------

class ExperimentSink final : public AgentEventSink {
 public:
  ExperimentSink(const JobSpec& job, const sim::Scenario& scenario, HistoryStore& store,
                 PredictionEngine& engine, RecordingOutput& output, ExperimentSource& source,
                 const EngineConfig& config)
      : job_(job), scenario_(scenario), store_(store), engine_(engine), output_(output),
        source_(source), config_(config), auto_(auto_config()) {
    probability_.risk_threshold = job.risk_level;
  }

  void attach(sim::Simulation& s) { sim_ = &s; }
  /// Full stack: every event also goes to `service` (the DDS link), whose answers arrive in
  /// `answers` before each lifecycle call returns; those make the rows' `paper` verdicts.
  void attach_service(AgentEventSink& service, RecordingOutput& answers) {
    service_ = &service;
    service_output_ = &answers;
  }
  /// Full stack: predictions received from the service.
  std::size_t service_predictions() const { return service_predictions_; }
  /// Full stack: of those, how many equal the in-process engine's.
  std::size_t service_agree() const { return service_agree_; }

  void on_task_started(const TaskStarted& e) override {
    if (in_branch()) return;
    Open o;
    ExperimentRow& r = o.row;
    r.experiment = job_.experiment;
    r.config = job_.config;
    r.size = std::to_string(job_.history_capacity);
    const auto [phase, trial] = source_.phase_of(e.task_id);
    r.phase = phase;
    r.trial = trial;
    r.task_id = e.task_id;
    r.robot = e.robot_id;
    if (const int unit = source_.unit_of(e.task_id); unit >= 0) r.robot += "#" + std::to_string(unit);
    r.home = e.route.home.name;
    r.goal = e.route.goal.name;
    r.start_tod_s = scenario_.time_of_day(e.started_at_s - scenario_.start_epoch_s);
    r.activity = scenario_.activity_factor(r.start_tod_s);
    r.dl_s = e.deadline_s;
    o.route = e.route;
    read_at_start(o);
    open_[e.task_id] = std::move(o);
    engine_.on_task_started(e);
    if (service_ != nullptr) service_->on_task_started(e);
  }

  void on_progress(const TaskProgress& e) override {
    if (in_branch()) return;
    engine_.on_progress(e);
    if (service_ != nullptr) service_->on_progress(e);
    auto it = open_.find(e.task_id);
    if (it == open_.end()) return;
    Open& o = it->second;
    if (o.row.phase == "learning" || !o.start_stats || o.start_stats->count < config_.prediction.min_history) {
      return;
    }
    // As the service takes it (PredictionEngine).
    std::optional<ProgressState> state =
        progress_state_of(e, o.route, o.row.dl_s, o.at_goal ? o.row.cet_s : -1.0);
    if (!state) return;
    ProgressState& ps = *state;
    apply_pace_reference(ps, o.pace);
    const MissRisk risk = early_miss_probability(ps, *o.start_stats, probability_);
    if (!risk.valid) return;
    if (o.row.p_start < 0.0) o.row.p_start = risk.probability;
    if (!ps.returning && ps.leg_fraction >= 0.5 && o.row.p_mid < 0.0) o.row.p_mid = risk.probability;
    if (!ps.returning && risk.probability >= job_.early_risk_level && o.row.warn_s < 0.0) o.row.warn_s = e.elapsed_s;
  }

  void on_goal_reached(const GoalReached& e) override {
    if (in_branch()) return;
    auto it = open_.find(e.task_id);
    if (it != open_.end() && predict_all(it->second, e)) {
      return;  // a re-simulation child: leave the engine alone
    }
    engine_.on_goal_reached(e);
    std::optional<Prediction> published = output_.take_prediction(e.task_id);
    if (service_ != nullptr) {
      service_->on_goal_reached(e);  // returns once the service's prediction has come
      const std::optional<Prediction> local = published;
      published = service_output_->take_prediction(e.task_id);
      if (published) {
        ++service_predictions_;
        if (local && same_prediction(*local, *published)) ++service_agree_;
      }
    }
    if (it != open_.end() && published) it->second.row.paper = verdict_text(published->verdict);
  }

  void on_task_finished(const TaskFinished& e) override {
    if (in_branch()) return;
    engine_.on_task_finished(e);
    std::optional<OutcomeMessage> outcome = output_.take_outcome(e.task_id);
    if (service_ != nullptr) {
      service_->on_task_finished(e);  // returns once the service's outcome has come
      outcome = service_output_->take_outcome(e.task_id);
    }
    auto it = open_.find(e.task_id);
    if (it == open_.end()) return;
    Open o = std::move(it->second);
    open_.erase(it);
    ExperimentRow& r = o.row;
    r.pt_s = e.partial_time_s;
    r.tt_s = e.total_time_s;
    r.end = to_string(e.end);
    r.fixed_out = e.fixed_unknown_outbound;
    r.moving_out = e.moving_unknown_outbound;
    r.fixed_ret = e.fixed_unknown_return;
    r.moving_ret = e.moving_unknown_return;
    if (e.end == EndReason::Completed) r.missed = e.total_time_s > r.dl_s ? "1" : "0";
    if (e.end == EndReason::Completed && r.fixed_out + r.moving_out + r.fixed_ret + r.moving_ret == 0) {
      // What the engine keeps in the main history (Bookkeeping::main_record), per robot.
      RobotHistory& h = robot_history_[robot_key(r)];
      h.pt.push_back(r.pt_s);
      h.tt.push_back(r.tt_s);
      const auto cap = static_cast<std::size_t>(std::max<std::int64_t>(1, job_.history_capacity));
      while (h.pt.size() > cap) {
        h.pt.pop_front();
        h.tt.pop_front();
      }
    }
    if (outcome && outcome->has_correctness) {
      r.engine_correct = outcome->prediction_correct ? "1" : "0";
    }
    if (job_.run_for_s > 0.0) {
      r.phase = !o.judged ? "learning" : r.activity > 1.0 ? "peak" : r.activity < 1.0 ? "quiet" : "normal";
    }
    if (o.judged && !r.missed.empty()) {
      const bool missed = r.missed == "1";
      auto right = [missed](const std::string& v) { return (v == "miss") == missed; };
      auto_.observe({{AuxiliaryCriterion{}, right(r.off)},
                     {candidates_.latest5, right(r.latest5)},
                     {candidates_.all, right(r.all)},
                     {candidates_.window, right(r.window)}});
    }
    rows_.push_back(std::move(r));
  }

  /// True in a re-simulation child.
  bool in_branch() const { return branch_fd_ >= 0; }
  /// In a child, once: the salt to re-seed the simulation with after the fork's step.
  std::optional<std::uint64_t> take_pending_salt() {
    std::optional<std::uint64_t> s = pending_salt_;
    pending_salt_.reset();
    return s;
  }

  /// In a child: ends the process once the re-simulated task has finished (or run too long).
  void check_branch(const sim::Simulation& s) {
    const auto& results = s.results();
    for (; branch_seen_ < results.size(); ++branch_seen_) {
      const sim::TaskRecord& rec = results[branch_seen_];
      if (rec.task_id != branch_task_) continue;
      BranchResult out;
      out.total_time_s = rec.total_time_s;
      out.completed = rec.end == EndReason::Completed ? 1 : 0;
      write_all(branch_fd_, &out, sizeof out);
      ::_exit(0);
    }
    if (s.time_s() > branch_give_up_s_) ::_exit(3);
  }

  std::vector<ExperimentRow>& rows() { return rows_; }
  std::size_t branches() const { return branches_; }
  std::size_t branch_failures() const { return branch_failures_; }

 private:
  struct Open {
    ExperimentRow row;
    RouteKey route;
    std::optional<RouteStatistics> start_stats;
    std::optional<RouteStatistics> start_robot_stats;  ///< the robot's own records of the route
    /// The history as read at the start (prediction.history_read: task_start, as the
    /// service): each candidate criterion's correction and the automatic mechanism's choice.
    AuxiliaryCorrection start_latest5, start_all, start_window;
    AuxiliaryCriterion start_choice;
    bool judged = false;
    bool at_goal = false;  ///< its GoalReached has come (row.cet_s is set)
    PaceReference pace;
  };

  /// The per-robot history's own minimum: a robot of a fleet has a share of the route's
  /// records, so it predicts from fewer (paper's min_history is for the whole route).
  static constexpr std::size_t kMinRobotHistory = 10;

  /// Main-history records of one robot on one route (the `perrobot` column).
  struct RobotHistory {
    std::deque<double> pt;
    std::deque<double> tt;
  };

  static std::string robot_key(const ExperimentRow& r) { return r.home + "|" + r.goal + "|" + r.robot; }

  std::optional<RouteStatistics> robot_statistics(const ExperimentRow& r) const {
    auto it = robot_history_.find(robot_key(r));
    if (it == robot_history_.end() || it->second.pt.empty()) return std::nullopt;
    const std::vector<double> pt(it->second.pt.begin(), it->second.pt.end());
    const std::vector<double> tt(it->second.tt.begin(), it->second.tt.end());
    return compute_statistics(pt, tt, std::vector<double>(pt.size(), 0.0));
  }

  static bool same_prediction(const Prediction& a, const Prediction& b) {
    // The slack is NaN (not known) for both when there is no history.
    const bool same_slack = (std::isnan(a.slack_s) && std::isnan(b.slack_s)) ||
                            std::abs(a.slack_s - b.slack_s) <= 1e-6;
    return a.mode == b.mode && a.verdict == b.verdict && a.history_count == b.history_count &&
           same_slack;
  }

  static AutoAuxiliaryConfig auto_config() {
    AutoAuxiliaryConfig c;
    const Candidates k;
    c.candidates = {k.latest5, k.all, k.window};
    return c;
  }

  AuxiliaryCorrection correction_now(const RouteKey& route, const AuxiliaryCriterion& criterion) {
    return apply_majority_rule(store_.auxiliary_records(route, config_.matching, criterion));
  }

  AuxiliaryCriterion window_at(double start_tod_s) const {
    AuxiliaryCriterion window = candidates_.window;
    window.window = period_window(scenario_, start_tod_s);
    return window;
  }

  /// Reads the history for a task as the service does at its start.
  void read_at_start(Open& o) {
    o.start_stats = store_.route_statistics(o.route, config_.matching);
    o.start_robot_stats = robot_statistics(o.row);
    o.start_latest5 = correction_now(o.route, candidates_.latest5);
    o.start_all = correction_now(o.route, candidates_.all);
    o.start_window = correction_now(o.route, window_at(o.row.start_tod_s));
    o.start_choice = auto_.current();
  }

  Prediction with_correction(const GoalState& gs, const std::optional<RouteStatistics>& stats,
                             const AuxiliaryCorrection& correction, CriterionKind kind) {
    return predict(gs, stats, config_.prediction, correction, kind);
  }

  /// Every predictor at the goal. Returns true in a re-simulation child.
  bool predict_all(Open& o, const GoalReached& e) {
    ExperimentRow& r = o.row;
    r.cet_s = e.cet_s;
    o.at_goal = true;
    const GoalState gs = goal_state_of(e, r.dl_s);
    // What the task is predicted from: as read at its start, or now (history_read: goal).
    if (config_.history_read == HistoryRead::Goal) read_at_start(o);
    const std::optional<RouteStatistics>& stats = o.start_stats;
    const Prediction off = predict(gs, stats, config_.prediction);
    r.history = static_cast<int>(off.history_count);
    r.pat_s = off.pat_s;
    r.tat_s = off.tat_s;
    if (off.mode != Mode::Prediction || r.phase == "learning") {
      r.p_start = r.p_mid = r.warn_s = -1.0;
      return false;
    }
    o.judged = true;
    r.off = verdict_text(off.verdict);
    r.latest5 = verdict_text(
        with_correction(gs, stats, o.start_latest5, CriterionKind::LatestN).verdict);
    r.all = verdict_text(with_correction(gs, stats, o.start_all, CriterionKind::All).verdict);
    r.window =
        verdict_text(with_correction(gs, stats, o.start_window, CriterionKind::TimeWindow).verdict);
    if (o.start_robot_stats && o.start_robot_stats->count >= kMinRobotHistory) {
      PredictionConfig own = config_.prediction;
      own.min_history = kMinRobotHistory;
      r.perrobot = verdict_text(predict(gs, o.start_robot_stats, own).verdict);
    }
    const AuxiliaryCriterion& choice = o.start_choice;
    r.auto_choice = to_string(choice.kind);
    switch (choice.kind) {
      case CriterionKind::None: r.autoaux = r.off; break;
      case CriterionKind::LatestN: r.autoaux = r.latest5; break;
      case CriterionKind::All: r.autoaux = r.all; break;
      case CriterionKind::TimeWindow: r.autoaux = r.window; break;
    }
    const MissRisk pm = miss_probability_at_goal(gs, stats ? &*stats : nullptr, off, probability_);
    if (pm.valid) {
      r.p_miss = pm.probability;
      r.pmiss = pm.probability >= job_.risk_level ? "miss" : "meet";
      if (r.warn_s < 0.0 && pm.probability >= job_.risk_level) r.warn_s = e.cet_s;
    }
    ProbabilityConfig with_velocity = probability_;
    with_velocity.condition_on_velocity = true;
    const MissRisk pv = miss_probability_at_goal(gs, stats ? &*stats : nullptr, off, with_velocity);
    if (pv.valid) {
      r.p_miss_v = pv.probability;
      r.pmissv = pv.probability >= job_.risk_level ? "miss" : "meet";
    }
    r.early = r.warn_s >= 0.0 ? "miss" : "meet";
    if (job_.limit_branches > 0 && sim_ != nullptr) return run_branches(o, e);
    return false;
  }

  static void write_all(int fd, const void* data, std::size_t n) {
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
      const ssize_t w = ::write(fd, p, n);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) ::_exit(4);
      p += w;
      n -= static_cast<std::size_t>(w);
    }
  }

  static bool read_all(int fd, void* data, std::size_t n) {
    char* p = static_cast<char*>(data);
    while (n > 0) {
      const ssize_t got = ::read(fd, p, n);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) return false;
      p += got;
      n -= static_cast<std::size_t>(got);
    }
    return true;
  }

  /// The limit: M children, each re-seeded, each running the task to its end. Returns true
  /// in a child (which goes on simulating), false in the parent once all have reported.
  bool run_branches(Open& o, const GoalReached& e) {
    ExperimentRow& r = o.row;
    std::size_t missed = 0;
    std::size_t got = 0;
    for (std::size_t k = 0; k < job_.limit_branches; ++k) {
      int fds[2];
      if (::pipe(fds) != 0) throw std::runtime_error("limit: pipe() failed");
      const pid_t pid = ::fork();
      if (pid < 0) throw std::runtime_error("limit: fork() failed");
      if (pid == 0) {
        ::close(fds[0]);
        branch_fd_ = fds[1];
        branch_task_ = e.task_id;
        branch_seen_ = sim_->results().size();
        branch_give_up_s_ = sim_->time_s() + scenario_.tasks.abort_after_s + 60.0;
        // reseed_noise() may not be called inside step(): it is done right after this step.
        // The goal's redraw waits for it; only the dwell time at the goal, drawn in this
        // step, is shared with the parent.
        pending_salt_ = sim::mix_seed(job_.seed, sim::hash_name(e.task_id) + 7919 * (k + 1));
        source_.hold_goal_events();
        return true;
      }
      ::close(fds[1]);
      BranchResult res;
      const bool ok = read_all(fds[0], &res, sizeof res);
      ::close(fds[0]);
      int status = 0;
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      ++branches_;
      if (!ok || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        ++branch_failures_;
        continue;
      }
      ++got;
      if (res.completed == 0 || res.total_time_s > r.dl_s) ++missed;
    }
    r.limit_n = static_cast<int>(got);
    if (got > 0) {
      r.limit_p = static_cast<double>(missed) / static_cast<double>(got);
      r.limit = 2 * missed > got ? "miss" : "meet";
    }
    return false;
  }

  const JobSpec& job_;
  const sim::Scenario& scenario_;
  HistoryStore& store_;
  PredictionEngine& engine_;
  RecordingOutput& output_;
  ExperimentSource& source_;
  EngineConfig config_;
  ProbabilityConfig probability_;
  Candidates candidates_;
  AutoAuxiliary auto_;
  sim::Simulation* sim_ = nullptr;
  AgentEventSink* service_ = nullptr;
  RecordingOutput* service_output_ = nullptr;
  std::size_t service_predictions_ = 0;
  std::size_t service_agree_ = 0;
  std::map<std::string, Open> open_;
  std::map<std::string, RobotHistory> robot_history_;
  std::vector<ExperimentRow> rows_;
  std::size_t branches_ = 0;
  std::size_t branch_failures_ = 0;
  int branch_fd_ = -1;
  std::optional<std::uint64_t> pending_salt_;
  std::string branch_task_;
  std::size_t branch_seen_ = 0;
  double branch_give_up_s_ = 0.0;
};

sim::Scenario prepare_scenario(const JobSpec& job) {
  sim::Scenario s = sim::load_scenario(job.scenario);
  if (job.robots > 0 && job.robots < s.robots.size()) s.robots.resize(job.robots);
  if (!job.noise_preset.empty()) {
    const std::optional<sim::DriveNoise> preset = sim::noise_preset(job.noise_preset);
    if (!preset) throw std::invalid_argument("job " + job.name + ": noise_preset: unknown preset '" + job.noise_preset + "'");
    for (sim::RobotDef& r : s.robots) r.noise = *preset;
  }
  if (job.noise) {
    for (sim::RobotDef& r : s.robots) r.noise = *job.noise;
  }
  if (job.fleet_robots > 0 && s.robots.size() != 1) {
    throw std::invalid_argument("job " + job.name + ": fleet_robots: needs a scenario with one robot");
  }
  if (job.start_time_of_day_s >= 0.0) {
    // Move the clock to the same day at the requested local time.
    const double tod = s.time_of_day(0.0);
    s.start_epoch_s += job.start_time_of_day_s - tod;
  }
  for (const auto& [name, after] : job.obstacles_after_tasks) {
    bool found = false;
    for (sim::FixedObstacleDef& f : s.fixed_obstacles) {
      if (f.name == name) {
        f.after_tasks = after;
        found = true;
      }
    }
    for (sim::MovingObstacleDef& m : s.moving_obstacles) {
      if (m.name == name) {
        m.after_tasks = after;
        found = true;
      }
    }
    if (!found) {
      throw std::invalid_argument("job " + job.name + ": obstacles_after_tasks: no obstacle '" + name + "'");
    }
  }
  if (job.clear_return_obstacles) {
    const double t = job.clear_time_of_day_s;
    for (const sim::FixedObstacleDef& f : s.fixed_obstacles) {
      if (f.redraw != sim::Redraw::GoalReached) continue;
      const bool inside = f.appear_at_s <= f.disappear_at_s ? (t >= f.appear_at_s && t < f.disappear_at_s)
                                                            : (t >= f.appear_at_s || t < f.disappear_at_s);
      if (inside) {
        throw std::invalid_argument("job " + job.name + ": clear_time_of_day_s: inside the appear window of '" +
                                    f.name + "', so a redraw there cannot take it away");
      }
    }
  }
  return s;
}

}  // namespace

std::vector<ExperimentRow> run_job(const JobSpec& job, JobSummary& summary, const JobProgress& progress,
                                   const std::optional<sim::DdsLinkConfig>& full_stack, const JobEnd& at_end) {
  validate_job(job);
  if (full_stack) {
    if (job.limit_branches > 0) {
      throw std::invalid_argument("job " + job.name + ": limit_branches: must be 0 over the full stack (no fork with DDS threads)");
    }
    for (const PhaseSpec& p : job.phases) {
      if (p.engine_auxiliary) {
        throw std::invalid_argument("job " + job.name + ": phases." + p.name +
                                    ".engine_auxiliary: not supported over the full stack");
      }
    }
  }
  const auto wall_start = std::chrono::steady_clock::now();
  const sim::Scenario scenario = prepare_scenario(job);

  MemoryHistoryStore store;
  Environment env;
  env.id = scenario.environment;
  env.time_zone = scenario.time_zone;
  env.history_capacity = job.history_capacity;
  store.put_environment(env);

  EngineConfig config;
  config.environments = {env.id};
  config.prediction.min_history = job.min_history;
  auto logger = std::make_shared<spdlog::logger>("experiment", std::make_shared<spdlog::sinks::null_sink_st>());
  logger->set_level(spdlog::level::off);
  RecordingOutput output;
  PredictionEngine engine(store, output, config, logger);

  ExperimentSource source(job, scenario, store, config.matching, job.seed);
  source.set_engine(&engine);
  ExperimentSink sink(job, scenario, store, engine, output, source, config);

  sim::SimulationOptions options;
  options.seed = job.seed;
  options.sink = &sink;
  options.task_source = &source;
  sim::Simulation sim(scenario, options);
  sink.attach(sim);
  source.attach(&sim);

  RecordingOutput service_answers;
  std::unique_ptr<sim::ServiceLink> link;
  if (full_stack) {
    std::vector<std::string> robots;
    for (const auto& r : sim.robots()) robots.push_back(r->name());
    if (scenario.tasks.routes.empty()) throw std::invalid_argument("job " + job.name + ": the scenario has no route");
    const sim::RouteDef& probe = scenario.tasks.routes.front();
    link = sim::make_dds_link(*full_stack, robots, scenario.route_key(probe.home, probe.goal), service_answers);
    sink.attach_service(link->agent_sink(), service_answers);
  }

  // Generous bound on simulated time, so that a run that stops making progress still ends.
  const double max_sim_s = job.run_for_s > 0.0
                               ? job.run_for_s + 2.0 * scenario.tasks.abort_after_s
                               : static_cast<double>(source.expected() + 50) * (scenario.tasks.abort_after_s + 60.0);
  std::uint64_t steps = 0;
  for (;;) {
    if (!sink.in_branch()) {
      const bool all_done = source.exhausted() && sim.results().size() >= source.started();
      if (all_done || sim.time_s() > max_sim_s) break;
    }
    try {
      sim.step();
    } catch (const sim::StuckRobot& e) {
      if (sink.in_branch()) ::_exit(3);  // a re-simulation that gets stuck does not report
      // The run cannot go on; what finished so far stays (the report says the run ended early).
      std::fprintf(stderr, "punctual-experiments: run %s ended early: %s\n", job.name.c_str(),
                   e.what());
      summary.stuck_at_s = std::max(sim.time_s(), 1e-3);
      break;
    }
    if (sink.in_branch()) {
      if (auto salt = sink.take_pending_salt()) {
        sim.reseed_noise(*salt);
        source.release_held();
      }
      sink.check_branch(sim);
      continue;
    }
    if (progress && ++steps % 4000 == 0) {
      if (job.run_for_s > 0.0) {
        progress(static_cast<std::size_t>(std::min(sim.time_s(), job.run_for_s)),
                 static_cast<std::size_t>(job.run_for_s));
      } else {
        progress(sim.results().size(), source.expected());
      }
    }
  }

  if (at_end && !sink.in_branch()) at_end(sim);
  summary.tasks = sim.results().size();
  summary.simulated_s = sim.time_s();
  summary.branches = sink.branches();
  summary.branch_failures = sink.branch_failures();
  const EngineStats es = engine.stats();
  summary.engine_predictions = es.predictions;
  summary.engine_rejected = es.rejected;
  summary.classifier_accuracy = sim.classifier().accuracy();
  summary.full_stack = full_stack.has_value();
  summary.service_predictions = sink.service_predictions();
  summary.service_agree = sink.service_agree();
  link.reset();
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  std::vector<ExperimentRow> rows = std::move(sink.rows());
  std::sort(rows.begin(), rows.end(), [](const ExperimentRow& a, const ExperimentRow& b) { return a.trial < b.trial; });
  return rows;
}

}  // namespace punctual::experiments
