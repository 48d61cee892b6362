#include <punctual/engine/PredictionEngine.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Matching.hpp>
#include <punctual/core/Statistics.hpp>

#include "EndedTasks.hpp"
#include "EscapedLog.hpp"
#include "HeldEvents.hpp"
#include "InputChecks.hpp"
#include "OutputThrottle.hpp"
#include "RouteCache.hpp"
#include "TasksInFlight.hpp"

namespace punctual {

using engine_detail::check;
using engine_detail::Ended;
using engine_detail::EndedTasks;
using engine_detail::Held;
using engine_detail::HeldEvent;
using engine_detail::HeldEvents;
using engine_detail::InFlight;
using engine_detail::Log;
using engine_detail::OutputThrottle;
using engine_detail::RouteCache;
using engine_detail::TasksInFlight;
using engine_detail::usable_id;

namespace {

// Rejections are rate-limited per kind and field: the key joins the two.
constexpr char kWarningKeySeparator = '\x1f';
std::string warning_key(const char* kind, const std::string& field) {
  return std::string(kind) + kWarningKeySeparator + field;
}

// The store keeps times to the microsecond: a replayed event is "the same" within that.
bool same_time(double a, double b) { return std::fabs(a - b) <= 1e-5; }

bool same_goal(const GoalReached& a, const GoalReached& b) {
  return same_time(a.cet_s, b.cet_s) && a.fixed_unknown_outbound == b.fixed_unknown_outbound &&
         a.moving_unknown_outbound == b.moving_unknown_outbound &&
         same_time(a.moving_avoidance_outbound_s, b.moving_avoidance_outbound_s);
}

// The first differing field of two goals, for the rejection message.
const char* differing_goal_field(const GoalReached& a, const GoalReached& b) {
  if (!same_time(a.cet_s, b.cet_s)) return "cet_s";
  if (a.fixed_unknown_outbound != b.fixed_unknown_outbound) return "fixed_unknown_outbound";
  if (a.moving_unknown_outbound != b.moving_unknown_outbound) return "moving_unknown_outbound";
  return "moving_avoidance_outbound_s";
}

// A replay of a start, not another task under the same id.
bool same_start(const TaskStarted& a, const TaskStarted& b) {
  return a.robot_id == b.robot_id && same_time(a.started_at_s, b.started_at_s) &&
         same_time(a.deadline_s, b.deadline_s) && a.route.environment == b.route.environment &&
         a.route.home.name == b.route.home.name && a.route.goal.name == b.route.goal.name;
}

bool is_goal(const HeldEvent& e) {
  return std::holds_alternative<GoalReached>(e);
}

bool same_criterion(const AuxiliaryCriterion& a, const AuxiliaryCriterion& b) {
  if (a.kind != b.kind) return false;
  switch (a.kind) {
    case CriterionKind::LatestN: return a.latest_n == b.latest_n;
    case CriterionKind::TimeWindow:
      return a.window.start_minute == b.window.start_minute &&
             a.window.end_minute == b.window.end_minute &&
             a.window.weekday_mask == b.window.weekday_mask &&
             a.window.month_mask == b.window.month_mask;
    default: return true;
  }
}

// Index of `criterion` in `options` (AutoAuxiliary::options()); 0 ("off") when absent.
std::size_t option_index(const std::vector<AuxiliaryCriterion>& options,
                         const AuxiliaryCriterion& criterion) {
  for (std::size_t i = 1; i < options.size(); ++i) {
    if (same_criterion(options[i], criterion)) return i;
  }
  return 0;
}

// "none", "latest_n(5)", "all", "time_window(420-570,wd=0x1f,mo=0x0)" for log lines.
std::string describe(const AuxiliaryCriterion& c) {
  switch (c.kind) {
    case CriterionKind::LatestN: return fmt::format("latest_n({})", c.latest_n);
    case CriterionKind::TimeWindow:
      return fmt::format("time_window({}-{},wd={:#x},mo={:#x})", c.window.start_minute,
                         c.window.end_minute, c.window.weekday_mask, c.window.month_mask);
    default: return to_string(c.kind);
  }
}

std::string describe_scores(const AutoAuxiliary& a) {
  const std::vector<std::size_t> scores = a.scores();
  std::string text;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (!text.empty()) text += ',';
    text += describe(a.options()[i]) + ':' + std::to_string(scores[i]);
  }
  return text;
}

// The outcome of a booked task, as finish_locked() publishes it and a replayed finish
// publishes it again from the stored row.
OutcomeMessage outcome_message(const std::string& robot_id, const std::string& environment,
                               const std::optional<Prediction>& prediction,
                               const TaskResult& result, const Bookkeeping& booking) {
  OutcomeMessage outcome;
  outcome.task_id = result.task_id;
  outcome.robot_id = robot_id;
  outcome.environment = environment;
  outcome.mode = prediction ? prediction->mode : Mode::Learning;
  outcome.verdict = prediction ? prediction->verdict : Verdict::Unknown;
  outcome.deadline_met = booking.deadline_met;
  outcome.has_correctness = booking.prediction_correct.has_value();
  outcome.prediction_correct = booking.prediction_correct.value_or(false);
  outcome.deadline_s = result.deadline_s;
  outcome.total_time_s = result.total_time_s;
  outcome.end = result.end;
  outcome.entered_main_history = booking.main_record.has_value();
  outcome.entered_auxiliary_history = booking.auxiliary_record.has_value();
  return outcome;
}

}  // namespace

PredictionEngine::PredictionEngine(HistoryStore& store, ServiceOutputSink& output,
                                   EngineConfig config, std::shared_ptr<spdlog::logger> logger,
                                   EngineMetrics* metrics)
    : store_(store),
      output_(output),
      config_(std::move(config)),
      log_(std::make_unique<Log>(logger ? std::move(logger) : spdlog::default_logger())),
      metrics_(metrics != nullptr ? metrics : &no_metrics_) {
  validate_config(config_);
  if (!config_.clock_s) {
    config_.clock_s = [] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
          .count();
    };
  }
  throttle_ = std::make_unique<OutputThrottle>(
      config_.summary_min_interval_s, config_.rejection_log_per_s,
      [this](const std::vector<std::string>& due,
             const std::vector<RateLimiter::Suppressed>& suppressed) {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const RateLimiter::Suppressed& s : suppressed) {
          log_suppressed(s.key, s.count, s.window_s);
        }
        for (const std::string& env : due) publish_summary_locked(env, false);
      });
  cache_ = std::make_unique<RouteCache>(store_, config_.matching, config_.auxiliary, automatic_,
                                        stats_.store_errors, *log_);
  tasks_ = std::make_unique<TasksInFlight>();
  ended_ = std::make_unique<EndedTasks>(config_.remembered_tasks);
  held_ = std::make_unique<HeldEvents>(config_.held_events);
  reused_ = std::make_unique<EndedTasks>(config_.remembered_tasks);
  std::lock_guard<std::mutex> lock(mutex_);
  environments_.insert(config_.environments.begin(), config_.environments.end());
  for (auto& [environment, setting] : config_.auxiliary) {
    if (setting.mode != AuxiliaryMode::Auto) continue;
    const AutoAuxiliary& a = automatic_.try_emplace(environment, setting.automatic).first->second;
    setting.enabled = a.enabled();
    setting.criterion = a.current();
    std::string options;
    for (const AuxiliaryCriterion& c : a.options()) {
      options += (options.empty() ? "" : ",") + describe(c);
    }
    log_->info("event=auxiliary_auto environment={} window={} enable_after_wrong={} options={}",
               environment, setting.automatic.window, setting.automatic.enable_after_wrong,
               options);
  }
  resume();
}

PredictionEngine::~PredictionEngine() = default;

// ---- resume -----------------------------------------------------------------------------

void PredictionEngine::resume() {
  // A store that cannot list its open tasks cannot be resumed from: let it throw.
  const std::vector<TaskRow> rows = store_.open_tasks();
  for (const TaskRow& row : rows) {
    if (!config_.owned_environments.empty() &&
        config_.owned_environments.count(row.started.route.environment) == 0) {
      continue;  // another instance's (a shard sharing this store)
    }
    InFlight t;
    t.started = row.started;
    t.state = row.state;
    t.goal = row.goal;
    t.prediction = row.prediction;
    t.cache_key = cache_->acquire(row.started.route);
    t.snapshot = row.snapshot;
    t.resumed_before_goal = !row.prediction;
    environments_.insert(row.started.route.environment);
    const std::string id = row.started.task_id;
    const InFlight& in = tasks_->put(id, std::move(t));
    ++stats_.resumed;
    publish_accepted_locked(id, in);
    if (in.prediction && in.goal) {
      PredictionMessage m;
      m.task_id = id;
      m.robot_id = in.started.robot_id;
      m.environment = in.started.route.environment;
      m.prediction = *in.prediction;
      m.made_at_s = in.started.started_at_s + in.goal->cet_s;
      try {
        output_.publish_prediction(m);
      } catch (const std::exception& e) {
        log_->error("event=publish_failed what=prediction task={} error=\"{}\"", id, e.what());
      }
    }
  }
  // Two open tasks of one robot: the earlier ones were replaced and wait for their finish.
  std::set<std::string> robots;
  for (const TaskRow& row : rows) robots.insert(row.started.robot_id);
  for (const std::string& robot : robots) {
    std::string current;
    double latest = 0.0;
    for (const TaskRow& row : rows) {
      if (row.started.robot_id != robot) continue;
      if (current.empty() || row.started.started_at_s > latest) {
        current = row.started.task_id;
        latest = row.started.started_at_s;
      }
    }
    tasks_->mark_replaced(robot, latest, current, clock_now_s());
    tasks_->note_robot_time(robot, latest);
  }
  log_->info("event=resumed tasks_in_flight={} routes_cached={}", tasks_->size(),
             cache_->size());
}

// ---- history of a task -----------------------------------------------------------------

AuxiliarySetting PredictionEngine::setting_locked(const std::string& environment) const {
  return cache_->setting(environment);
}

const HistorySnapshot* PredictionEngine::history_for(const InFlight& task,
                                                     HistorySnapshot& scratch) const {
  if (config_.history_read == HistoryRead::TaskStart && task.snapshot) return &*task.snapshot;
  std::optional<HistorySnapshot> now = cache_->snapshot(task.cache_key);
  if (!now) return nullptr;
  scratch = std::move(*now);
  return &scratch;
}

void PredictionEngine::publish_accepted_locked(const std::string& task_id, const InFlight& task) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  TaskAcceptedMessage m;
  m.task_id = task_id;
  m.robot_id = task.started.robot_id;
  m.environment = task.started.route.environment;
  m.deadline_s = task.started.deadline_s;
  m.accepted_at_s = task.started.started_at_s;
  m.min_history = config_.prediction.min_history;
  m.pat_s = m.tat_s = m.expected_total_s = nan;
  HistorySnapshot scratch;
  if (const HistorySnapshot* h = history_for(task, scratch)) {
    if (h->statistics) {
      m.history_count = h->statistics->count;
      m.pat_s = h->statistics->pat_s;
      m.tat_s = h->statistics->tat_s;
      m.expected_total_s = h->statistics->tat_s;
    }
    if (h->auxiliary_enabled) {
      m.criterion = h->criterion.kind;
      if (automatic_.count(m.environment) != 0) {
        const std::vector<AuxiliaryCriterion>& options =
            automatic_.at(m.environment).options();
        const std::size_t i = option_index(options, h->criterion);
        if (i < h->option_corrections.size()) {
          m.auxiliary_count = h->option_corrections[i].records;
        }
      } else {
        m.auxiliary_count = h->correction.records;
      }
    }
  }
  m.mode = m.history_count >= config_.prediction.min_history ? Mode::Prediction : Mode::Learning;
  try {
    output_.publish_task_accepted(m);
  } catch (const std::exception& e) {
    log_->error("event=publish_failed what=task_accepted task={} error=\"{}\"", task_id,
                e.what());
  }
}

Prediction PredictionEngine::decide(const GoalState& state,
                                    const std::optional<RouteStatistics>& stats,
                                    const std::optional<AuxiliaryCorrection>& correction,
                                    CriterionKind criterion) const {
  // The paper's formula, exactly as published, in every case.
  Prediction p = predict(state, stats, config_.prediction, correction, criterion);
  p.formula_verdict = p.verdict;
  p.predictor = static_cast<std::uint8_t>(PredictorKind::PaperFormula);
  const MissRisk risk =
      miss_probability_at_goal(state, stats ? &*stats : nullptr, p, config_.probability);
  if (risk.valid) p.miss_probability = risk.probability;
  if (config_.predictor == PredictorKind::MissProbability && risk.valid &&
      p.mode == Mode::Prediction) {
    p.predictor = static_cast<std::uint8_t>(PredictorKind::MissProbability);
    p.verdict = risk.probability >= config_.probability.risk_threshold ? Verdict::Miss
                                                                       : Verdict::Meet;
  }
  return p;
}

// ---- ended tasks and held events -------------------------------------------------------

std::optional<Ended> PredictionEngine::ended_task(const std::string& task_id) {
  if (auto known = ended_->find(task_id)) return known;
  std::optional<TaskRow> row;
  try {
    row = store_.task(task_id);
  } catch (const std::exception& e) {
    ++stats_.store_errors;
    log_->error("event=store_failed op=task task={} error=\"{}\"", task_id, e.what());
    return std::nullopt;
  }
  if (!row || (row->state != TaskState::Finished && row->state != TaskState::Abandoned)) {
    return std::nullopt;
  }
  ended_->remember(task_id, Ended{row->started.route.environment, row->goal.has_value()});
  return ended_->find(task_id);
}

void PredictionEngine::replay_held(const std::string& task_id) {
  std::vector<Held> mine = held_->take(task_id);
  if (mine.empty()) return;
  std::set<std::string> recount;
  for (const Held& h : mine) {
    // It was only early, not bad: no longer counted as rejected.
    auto counted = rejected_.find(h.counted_in);
    if (counted != rejected_.end() && counted->second > 0) --counted->second;
    if (stats_.rejected > 0) --stats_.rejected;
    recount.insert(h.counted_in);
  }
  for (const std::string& env : recount) publish_summary_locked(env);
  for (Held& h : mine) {
    HeldEvent& e = h.event;
    ++stats_.recovered;
    metrics_->held_event_applied(h.counted_in);
    log_->info("event=recovered task={} kind={}", task_id,
               is_goal(e) ? "goal_reached" : "task_finished");
    if (is_goal(e)) {
      goal_locked(std::get<GoalReached>(e));
    } else {
      finish_locked(std::get<TaskFinished>(e));
    }
  }
}

// ---- rejection and summaries -----------------------------------------------------------

std::string PredictionEngine::reject(const std::string& environment, RejectReason why,
                                     const char* kind, const std::string& task_id,
                                     const std::string& field, const std::string& reason) {
  const std::string env = label_locked(environment);
  ++stats_.rejected;
  ++rejected_[env];
  metrics_->event_rejected(env, why);
  // The task id may itself be the bad field: print it bounded.
  const std::string shown =
      task_id.size() > config_.max_string_length
          ? task_id.substr(0, config_.max_string_length) + "..."
          : task_id;
  const RateLimiter::Admission a = throttle_->admit_warning(warning_key(kind, field));
  if (a.suppressed > 0) log_suppressed(warning_key(kind, field), a.suppressed, a.window_s);
  if (a.pass) {
    log_->warn("event=rejected kind={} task=\"{}\" field={} environment={} reason=\"{}\"", kind,
               shown, field, env, reason);
  }
  publish_summary_locked(env);
  return env;
}

std::string PredictionEngine::label_locked(const std::string& environment) const {
  return environment.empty() || environments_.count(environment) == 0 ? std::string(kUnattributed)
                                                                      : environment;
}

std::string PredictionEngine::environment_of_locked(const std::string& task_id) const {
  if (const InFlight* task = tasks_->find(task_id)) return task->started.route.environment;
  if (auto ended = ended_->find(task_id)) return ended->environment;
  return std::string();
}

void PredictionEngine::log_suppressed(const std::string& key, std::uint64_t count,
                                      double window_s) {
  const auto at = key.find(kWarningKeySeparator);
  log_->warn("event=rejected_suppressed kind={} field={} count={} window_s={} "
             "reason=\"similar rejections not logged\"",
             key.substr(0, at), at == std::string::npos ? std::string() : key.substr(at + 1),
             count, window_s);
}

void PredictionEngine::publish_summary_locked(const std::string& environment, bool coalesce) {
  if (coalesce && !throttle_->summary_now(environment)) return;  // the throttle publishes it
  EnvironmentSummary s;
  if (environment == kUnattributed) {
    s.environment = environment;
  } else {
    try {
      s = store_.summary(environment);
    } catch (const std::exception& e) {
      ++stats_.store_errors;
      log_->error("event=store_failed op=summary environment={} error=\"{}\"", environment,
                  e.what());
      return;
    }
    s.environment = environment;
  }
  auto it = rejected_.find(environment);
  s.rejected_messages = it == rejected_.end() ? 0 : it->second;
  metrics_->summary_published(s);
  try {
    output_.publish_summary(s);
  } catch (const std::exception& e) {
    log_->error("event=publish_failed what=summary environment={} error=\"{}\"", environment,
                e.what());
  }
}

void PredictionEngine::publish_summaries() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const std::string& env : environments_) publish_summary_locked(env);
  if (rejected_.count(kUnattributed) != 0) publish_summary_locked(kUnattributed);
}

void PredictionEngine::add_environment(const std::string& environment) {
  std::lock_guard<std::mutex> lock(mutex_);
  environments_.insert(environment);
  config_.environments.insert(environment);  // configured from now on
}

// ---- task started ----------------------------------------------------------------------

void PredictionEngine::on_task_started(const TaskStarted& event) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  const std::string env =
      usable_id(event.route.environment, config_.max_string_length) ? event.route.environment
                                                                    : std::string();
  if (auto problem = check(event, config_.max_string_length, config_.plausibility)) {
    reject(env, RejectReason::InvalidField, "task_started", event.task_id, problem->field,
           problem->reason);
  } else if (!environment_allowed(env)) {
    reject("", RejectReason::UnknownEnvironment, "task_started", event.task_id,
           "route.environment",
           "'" + env + "' is not configured (engine.accept_unknown_environments is false)");
  } else {
    start_locked(event);
  }
  metrics_->event_received(label_locked(env));
}

bool PredictionEngine::environment_allowed(const std::string& environment) const {
  return config_.accept_unknown_environments || config_.environments.count(environment) != 0;
}

bool PredictionEngine::reject_reused_locked(const TaskStarted& event, const TaskStarted& earlier,
                                            const char* state) {
  if (same_start(event, earlier)) return false;
  // Once per reusing start: its own replays are duplicates, not new rejections.
  const std::string key = fmt::format("{}\n{}\n{:.6f}", event.task_id, event.robot_id,
                                      event.started_at_s);
  if (reused_->contains(key)) {
    ++stats_.duplicates;
    log_->debug("event=duplicate kind=task_started task={} (reused id, rejected before)",
                event.task_id);
    return true;
  }
  reused_->remember(key, Ended{});
  reject(earlier.route.environment, RejectReason::ReusedTaskId, "task_started", event.task_id, "task_id",
         fmt::format("already used by an earlier task ({}) of robot {} started at {:.3f}; this "
                     "start is of robot {} at {:.3f}",
                     state, earlier.robot_id, earlier.started_at_s, event.robot_id,
                     event.started_at_s));
  return true;
}

void PredictionEngine::start_locked(const TaskStarted& given) {
  TaskStarted event = given;
  if (event.route.obstacle_signature.empty()) {
    event.route.obstacle_signature = obstacle_signature(event.known_obstacles);
  }
  const std::string& id = event.task_id;
  const std::string& env = event.route.environment;

  if (const InFlight* known = tasks_->find(id)) {
    if (!reject_reused_locked(event, known->started, "in flight")) {
      ++stats_.duplicates;
      log_->debug("event=duplicate kind=task_started task={}", id);
      publish_accepted_locked(id, *known);  // the agent may have missed the first
    }
    return;
  }
  if (ended_->contains(id)) {
    std::optional<TaskRow> row;
    try {
      row = store_.task(id);
    } catch (const std::exception& e) {
      ++stats_.store_errors;
      log_->error("event=store_failed op=task task={} error=\"{}\"", id, e.what());
    }
    if (row && reject_reused_locked(event, row->started, "ended")) return;
    ++stats_.duplicates;
    log_->debug("event=duplicate kind=task_started task={} (ended)", id);
    return;
  }

  // The history is read now, before the robot moves (paper III-A), and kept with the task.
  std::string cache_key = cache_->acquire(event.route);
  std::optional<HistorySnapshot> snapshot = cache_->snapshot(cache_key);

  bool fresh = false;
  std::optional<TaskRow> existing;
  try {
    fresh = store_.start_task(event, snapshot);
    if (!fresh) existing = store_.task(id);
  } catch (const std::exception& e) {
    cache_->release(cache_key);
    ++stats_.store_errors;
    log_->error("event=store_failed op=start_task task={} error=\"{}\"", id, e.what());
    return;  // not tracked: a redelivered TaskStarted tries again
  }
  if (existing) {
    if (existing->state == TaskState::Finished || existing->state == TaskState::Abandoned) {
      cache_->release(cache_key);
      ended_->remember(id, Ended{existing->started.route.environment, existing->goal.has_value()});
      if (reject_reused_locked(event, existing->started, "ended")) return;
      ++stats_.duplicates;
      log_->debug("event=duplicate kind=task_started task={} (ended in store)", id);
      return;
    }
    if (reject_reused_locked(event, existing->started, "in flight")) {
      cache_->release(cache_key);
      return;
    }
    // Open in the store but not here (started by an earlier engine that this one did not
    // resume): take it over as the store has it, with the snapshot it was started with.
    ++stats_.duplicates;
    const std::string stored_key = cache_->acquire(existing->started.route);
    cache_->release(cache_key);
    cache_key = stored_key;
    event = existing->started;
    snapshot = existing->snapshot;
  } else if (fresh) {
    ++stats_.started;
  } else {
    cache_->release(cache_key);
    log_->error("event=store_inconsistent op=start_task task={} reason=\"refused, but no row\"",
                id);
    return;
  }

  // A robot runs one task at a time: an older task of this robot still in flight has
  // ended, but its finish may still be on its way (another topic, being repaired). It waits
  // for it, within the grace (replaced_grace_s, robot clock).
  for (const std::string& other_id : tasks_->of_robot(event.robot_id)) {
    const InFlight& other = *tasks_->find(other_id);
    if (other.replaced_at_s || other.started.started_at_s > event.started_at_s) continue;
    log_->info("event=task_replaced task={} robot={} by={} grace_s={}", other_id,
               event.robot_id, id, config_.replaced_grace_s);
  }
  tasks_->mark_replaced(event.robot_id, event.started_at_s, id, clock_now_s());
  expire_replaced_locked(event.robot_id, event.started_at_s, id);
  // A start that came after a later task's (a late replay): this one is the replaced one.
  const std::optional<double> latest = tasks_->latest_start(event.robot_id);

  InFlight t;
  t.started = event;
  t.cache_key = cache_key;
  t.snapshot = std::move(snapshot);
  if (existing) {
    t.state = existing->state;
    t.goal = existing->goal;
    t.prediction = existing->prediction;
  }
  if (latest && *latest > event.started_at_s) {
    t.replaced_at_s = *latest;
    t.replaced_seen_s = clock_now_s();
  }
  const AuxiliarySetting setting = setting_locked(env);
  log_->info("event=task_started task={} robot={} environment={} deadline_s={} history={} "
             "auxiliary={} auxiliary_mode={} history_read={}",
             id, event.robot_id, env, event.deadline_s,
             t.snapshot && t.snapshot->statistics ? t.snapshot->statistics->count : std::size_t{0},
             setting.enabled ? to_string(setting.criterion.kind) : "off",
             to_string(setting.mode), to_string(config_.history_read));
  InFlight& stored = tasks_->put(id, std::move(t));
  environments_.insert(env);
  publish_accepted_locked(id, stored);
  replay_held(id);
}

// ---- progress --------------------------------------------------------------------------

void PredictionEngine::on_progress(const TaskProgress& event) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  InFlight* task = tasks_->find(event.task_id);
  metrics_->event_received(
      label_locked(task == nullptr ? std::string() : task->started.route.environment));
  if (auto problem = check(event, config_.max_string_length, config_.plausibility)) {
    const std::string env = task == nullptr ? std::string() : task->started.route.environment;
    reject(env, RejectReason::InvalidField, "task_progress", event.task_id, problem->field,
           problem->reason);
    return;
  }
  if (task == nullptr) {
    log_->debug("event=dropped kind=task_progress task={} reason=\"not in flight\"",
                event.task_id);
    return;
  }
  if (task->started.robot_id != event.robot_id) {
    reject(task->started.route.environment, RejectReason::WrongRobot, "task_progress",
           event.task_id, "robot_id",
           "task belongs to robot " + task->started.robot_id);
    return;
  }
  const double at_s = task->started.started_at_s + event.elapsed_s;
  if (config_.early_warning.enabled) early_warning_locked(*task, event);
  expire_replaced_locked(event.robot_id, at_s, event.task_id);
}

void PredictionEngine::early_warning_locked(InFlight& task, const TaskProgress& event) {
  if (event.leg == Leg::Done) return;
  const EarlyWarningConfig& ew = config_.early_warning;
  if (task.last_warning_s && event.elapsed_s < *task.last_warning_s + ew.min_interval_s) {
    return;  // rate limit (and a stale sample that arrived late)
  }
  HistorySnapshot scratch;
  const HistorySnapshot* history = history_for(task, scratch);
  if (history == nullptr || !history->statistics || history->statistics->count < 2) {
    return;  // nothing to judge from (or the route is not cached: no store call here)
  }
  const RouteStatistics& stats = *history->statistics;
  const RouteKey& route = task.started.route;

  std::optional<ProgressState> state = progress_state_of(
      event, route, task.started.deadline_s, task.goal ? task.goal->cet_s : -1.0);
  if (!state) return;  // a return-leg report that overtook its GoalReached
  MissRisk risk;
  try {
    apply_pace_reference(*state, task.pace);
    risk = early_miss_probability(*state, stats, config_.probability);
  } catch (const std::invalid_argument& e) {
    log_->debug("event=early_warning_skipped task={} reason=\"{}\"", event.task_id, e.what());
    return;
  }
  if (!risk.valid) return;

  EarlyWarningMessage m;
  m.task_id = event.task_id;
  m.robot_id = event.robot_id;
  m.environment = route.environment;
  m.leg = event.leg;
  m.elapsed_s = event.elapsed_s;
  m.deadline_s = task.started.deadline_s;
  m.miss_probability = risk.probability;
  m.expected_total_s = risk.expected_total_s;
  m.sigma_s = risk.sigma_s;
  m.warning = risk.probability >= ew.risk_threshold;
  m.history_count = stats.count;
  task.last_warning_s = event.elapsed_s;
  ++stats_.early_warnings;
  try {
    output_.publish_early_warning(m);
  } catch (const std::exception& e) {
    log_->error("event=publish_failed what=early_warning task={} error=\"{}\"", event.task_id,
                e.what());
  }
  if (m.warning && !task.warned) {
    task.warned = true;
    log_->info("event=early_warning task={} robot={} environment={} leg={} elapsed_s={} "
               "deadline_s={} p_miss={:.3f} expected_total_s={:.3f} sigma_s={:.3f}",
               m.task_id, m.robot_id, m.environment, to_string(m.leg), m.elapsed_s,
               m.deadline_s, m.miss_probability, m.expected_total_s, m.sigma_s);
  } else {
    log_->debug("event=early_warning task={} leg={} elapsed_s={} p_miss={:.3f} warning={}",
                m.task_id, to_string(m.leg), m.elapsed_s, m.miss_probability, m.warning);
  }
}

// ---- goal reached ----------------------------------------------------------------------

void PredictionEngine::on_goal_reached(const GoalReached& event) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  metrics_->goal_received(event.task_id);
  metrics_->event_received(label_locked(environment_of_locked(event.task_id)));
  const std::optional<double> at_s = robot_time_locked(event.task_id, event.robot_id, event.cet_s);
  goal_locked(event);
  if (at_s) expire_replaced_locked(event.robot_id, *at_s, event.task_id);
}

void PredictionEngine::goal_locked(const GoalReached& event) {
  const std::string& id = event.task_id;
  InFlight* found = tasks_->find(id);
  if (auto problem = check(event, config_.max_string_length, config_.plausibility)) {
    const std::string env = found == nullptr ? std::string() : found->started.route.environment;
    reject(env, RejectReason::InvalidField, "goal_reached", id, problem->field,
           problem->reason);
    return;
  }
  if (found == nullptr) {
    if (auto ended = ended_task(id)) {
      if (ended->had_goal) {
        ++stats_.duplicates;
        log_->debug("event=duplicate kind=goal_reached task={} (ended)", id);
      } else {
        reject(ended->environment, RejectReason::OutOfOrder, "goal_reached", id, "order",
               "goal_reached after the task ended without reaching its goal");
      }
      return;
    }
    held_->hold(id, event,
                reject("", RejectReason::UnknownTask, "goal_reached", id, "task_id",
                "unknown task (no task_started seen; applied if it comes)"));
    return;
  }

  InFlight& task = *found;
  const std::string& env = task.started.route.environment;
  if (task.started.robot_id != event.robot_id) {
    reject(env, RejectReason::WrongRobot, "goal_reached", id, "robot_id",
           "task belongs to robot " + task.started.robot_id);
    return;
  }
  if (task.prediction) {
    if (task.goal && !same_goal(*task.goal, event)) {
      reject(env, RejectReason::ConflictingGoal, "goal_reached", id,
             differing_goal_field(*task.goal, event),
             "differs from the goal_reached already applied");
    } else {
      ++stats_.duplicates;
      log_->debug("event=duplicate kind=goal_reached task={}", id);
    }
    return;
  }

  // The prediction path: everything comes from the task's snapshot or the cache, nothing
  // from the store (but for a route that could not be read before).
  HistorySnapshot scratch;
  const HistorySnapshot* history = history_for(task, scratch);
  if (history == nullptr) {
    ++stats_.cache_misses;
    log_->warn("event=cache_miss task={} environment={}", id, env);
    // What the store holds now (or nothing, when it could not be read: LEARNING).
    scratch = cache_->reload(task.cache_key, task.started.route, id);
    history = &scratch;
  }

  const GoalState state = goal_state_of(event, task.started.deadline_s);

  Prediction prediction;
  std::vector<std::pair<AuxiliaryCriterion, Verdict>> replay;
  try {
    if (auto a = automatic_.find(env); a != automatic_.end()) {
      // What "off" and each candidate would say; the choice in force is published.
      const std::vector<AuxiliaryCriterion>& options = a->second.options();
      const std::size_t chosen = history->auxiliary_enabled
                                     ? option_index(options, history->criterion)
                                     : 0;
      for (std::size_t i = 0; i < options.size(); ++i) {
        std::optional<AuxiliaryCorrection> correction;
        if (i > 0) {
          correction = i < history->option_corrections.size()
                           ? history->option_corrections[i]
                           : apply_majority_rule({});
        }
        const Prediction p = decide(state, history->statistics, correction, options[i].kind);
        replay.emplace_back(options[i], p.verdict);
        if (i == chosen) prediction = p;
      }
    } else {
      std::optional<AuxiliaryCorrection> correction;
      CriterionKind criterion = CriterionKind::None;
      if (history->auxiliary_enabled) {
        correction = history->correction;
        criterion = history->criterion.kind;
      }
      prediction = decide(state, history->statistics, correction, criterion);
    }
  } catch (const std::invalid_argument& e) {
    reject(env, RejectReason::InvalidField, "goal_reached", id, "goal_state", e.what());
    return;
  }

  if (config_.leader_prediction) {
    if (std::optional<PredictionMessage> led = config_.leader_prediction(id)) {
      prediction = led->prediction;
      log_->info("event=leader_prediction_kept task={} verdict={} history={}", id,
                 to_string(prediction.verdict), prediction.history_count);
    }
  }

  PredictionMessage message;
  message.task_id = id;
  message.robot_id = event.robot_id;
  message.environment = env;
  message.prediction = prediction;
  message.made_at_s = task.started.started_at_s + event.cet_s;
  task.state = TaskState::AtGoal;
  task.goal = event;
  task.prediction = prediction;
  task.replay = std::move(replay);
  ++stats_.predictions;
  // With a journal (or memory), stored before it is published: killed in between, the
  // restarted engine publishes what it stored (resume()); the other way round, the fleet
  // would hold a prediction the store never had, and the robot's goal, acknowledged, is not
  // delivered again. A store that writes to PostgreSQL synchronously would make the
  // prediction wait a round trip (an outage's timeout): it is published first.
  const bool store_first = store_.records_goals_locally();
  if (store_first) record_goal_locked(event, prediction);
  try {
    output_.publish_prediction(message);
  } catch (const std::exception& e) {
    log_->error("event=publish_failed what=prediction task={} error=\"{}\"", id, e.what());
  }
  metrics_->prediction_published(label_locked(env), id, prediction.verdict,
                                 static_cast<PredictorKind>(prediction.predictor));
  log_->info(
      "event=prediction task={} robot={} environment={} mode={} verdict={} predictor={} "
      "formula_verdict={} p_miss={:.4f} history={} cet_s={} deadline_s={} slack_s={:.3f} "
      "aux={} aux_class={} correction_s={:.3f}",
      id, event.robot_id, env, to_string(prediction.mode), to_string(prediction.verdict),
      to_string(static_cast<PredictorKind>(prediction.predictor)),
      to_string(prediction.formula_verdict), prediction.miss_probability,
      prediction.history_count, event.cet_s, task.started.deadline_s, prediction.slack_s,
      to_string(prediction.criterion), to_string(prediction.auxiliary_class),
      prediction.auxiliary_correction_s);

  if (!store_first) record_goal_locked(event, prediction);
  replay_held(id);
  book_waiting_finish_locked(id);  // a resumed task's finish that came first
}

void PredictionEngine::record_goal_locked(const GoalReached& event, const Prediction& prediction) {
  try {
    if (!store_.record_goal(event, prediction)) {
      log_->warn("event=store_refused op=record_goal task={}", event.task_id);
    }
  } catch (const std::exception& e) {
    ++stats_.store_errors;
    log_->error("event=store_failed op=record_goal task={} error=\"{}\"", event.task_id, e.what());
  }
}

// ---- task finished ---------------------------------------------------------------------

void PredictionEngine::on_task_finished(const TaskFinished& event) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  metrics_->event_received(label_locked(environment_of_locked(event.task_id)));
  const std::optional<double> at_s =
      robot_time_locked(event.task_id, event.robot_id, event.total_time_s);
  // at_s is set only for a task in flight: its start is then known.
  const double started_at_s = at_s ? tasks_->find(event.task_id)->started.started_at_s : 0.0;
  finish_locked(event);
  if (!at_s) return;
  if (tasks_->find(event.task_id) == nullptr) {
    // Booked. The robot's finishes come from one writer, in order: the finish of a task it
    // ran before this one, not here yet, was lost (unless it is held, waiting for its goal).
    std::vector<std::string> lost = tasks_->replaced_before(event.robot_id, started_at_s);
    std::sort(lost.begin(), lost.end());
    for (const std::string& id : lost) {
      if (!held_->holds_finish(id)) abandon_locked(id, "replaced");
    }
  }
  expire_replaced_locked(event.robot_id, *at_s, event.task_id);
}

std::optional<double> PredictionEngine::robot_time_locked(const std::string& task_id,
                                                          const std::string& robot_id,
                                                          double offset_s) const {
  const InFlight* task = tasks_->find(task_id);
  if (task == nullptr || task->started.robot_id != robot_id || !std::isfinite(offset_s) ||
      offset_s < 0.0) {
    return std::nullopt;
  }
  return task->started.started_at_s + offset_s;
}

void PredictionEngine::expire_replaced_locked(const std::string& robot_id, double now_s,
                                              const std::string& except_id) {
  const double robot_now_s = tasks_->advance_robot_time(robot_id, now_s);
  std::vector<std::string> due = tasks_->replaced_due(robot_id, robot_now_s, clock_now_s(),
                                                      config_.replaced_grace_s, except_id);
  std::sort(due.begin(), due.end());
  for (const std::string& id : due) abandon_locked(id, "replaced");
}

void PredictionEngine::expire_replaced() {
  std::lock_guard<std::mutex> lock(mutex_);
  expire_goal_waits_locked();
  for (const std::string& robot : tasks_->robots_with_replaced()) {
    const std::optional<double> robot_now_s = tasks_->robot_time(robot);
    if (!robot_now_s) continue;
    std::vector<std::string> due =
        tasks_->replaced_due(robot, *robot_now_s, clock_now_s(), config_.replaced_grace_s, "");
    std::sort(due.begin(), due.end());
    for (const std::string& id : due) abandon_locked(id, "replaced");
  }
}

double PredictionEngine::clock_now_s() const { return config_.clock_s(); }

void PredictionEngine::expire_goal_waits_locked() {
  if (finishes_waiting_goal_.empty()) return;
  const double now_s = clock_now_s();
  std::vector<std::string> due;
  for (auto it = finishes_waiting_goal_.begin(); it != finishes_waiting_goal_.end();) {
    const InFlight* task = tasks_->find(*it);
    if (task == nullptr || !task->finish_before_goal) {
      it = finishes_waiting_goal_.erase(it);
      continue;
    }
    if (now_s - task->finish_waiting_since_s >= config_.resumed_goal_grace_s) due.push_back(*it);
    ++it;
  }
  for (const std::string& id : due) book_waiting_finish_locked(id);
}

bool PredictionEngine::book_waiting_finish_locked(const std::string& task_id) {
  finishes_waiting_goal_.erase(task_id);
  InFlight* task = tasks_->find(task_id);
  if (task == nullptr || !task->finish_before_goal) return false;
  const TaskFinished finish = std::move(*task->finish_before_goal);
  task->finish_before_goal.reset();
  task->goal_wait_over = true;  // booked now, with the goal's prediction if it came
  finish_locked(finish);
  return true;
}

void PredictionEngine::finish_locked(const TaskFinished& event) {
  const std::string& id = event.task_id;
  InFlight* found = tasks_->find(id);
  if (auto problem = check(event, config_.max_string_length, config_.plausibility)) {
    const std::string env = found == nullptr ? std::string() : found->started.route.environment;
    reject(env, RejectReason::InvalidField, "task_finished", id, problem->field,
           problem->reason);
    return;
  }
  if (found == nullptr) {
    if (auto ended = ended_task(id)) {
      ++stats_.duplicates;
      log_->debug("event=duplicate kind=task_finished task={}", id);
      // The engine that booked it may have stopped before publishing the outcome.
      if (!ended->outcome_published) republish_outcome_locked(id);
      return;
    }
    held_->hold(id, event,
                reject("", RejectReason::UnknownTask, "task_finished", id, "task_id",
                       "unknown task (no task_started seen; applied if it comes)"));
    return;
  }

  InFlight& task = *found;
  const std::string env = task.started.route.environment;
  if (task.started.robot_id != event.robot_id) {
    reject(env, RejectReason::WrongRobot, "task_finished", id, "robot_id",
           "task belongs to robot " + task.started.robot_id);
    return;
  }
  if (event.end == EndReason::Completed && !task.prediction && task.resumed_before_goal &&
      config_.leader_prediction) {
    // Taken over: the old leader predicted it, and its goal went to the old leader.
    if (std::optional<PredictionMessage> led = config_.leader_prediction(id)) {
      GoalReached g;
      g.task_id = id;
      g.robot_id = event.robot_id;
      g.cet_s = led->made_at_s - task.started.started_at_s;
      g.fixed_unknown_outbound = event.fixed_unknown_outbound;
      g.moving_unknown_outbound = event.moving_unknown_outbound;
      task.state = TaskState::AtGoal;
      task.goal = g;
      task.prediction = led->prediction;
      record_goal_locked(g, led->prediction);
      log_->info("event=leader_prediction_kept task={} verdict={} history={} (its goal went to "
                 "the previous leader)",
                 id, to_string(led->prediction.verdict), led->prediction.history_count);
    }
  }
  if (event.end == EndReason::Completed && !task.prediction) {
    if (!task.resumed_before_goal) {
      held_->hold(id, event,
                  reject(env, RejectReason::OutOfOrder, "task_finished", id, "order",
                         "completed before goal_reached (applied if it comes)"));
      return;
    }
    if (config_.resumed_goal_grace_s > 0.0 && !task.goal_wait_over) {
      // Resumed: its goal comes again with the robot's latest events, on another topic.
      if (!task.finish_before_goal) {
        task.finish_waiting_since_s = clock_now_s();
        finishes_waiting_goal_.insert(id);
        log_->info("event=finish_waits_for_goal task={} wait_s={} (resumed before its goal; "
                   "the goal's topic may deliver it later)",
                   id, config_.resumed_goal_grace_s);
      }
      task.finish_before_goal = event;
      return;
    }
    log_->warn("event=goal_missed task={} reason=\"no goal_reached within {} s of its finish "
               "(reached while the service was down); booked without a prediction\"",
               id, config_.resumed_goal_grace_s);
  }

  TaskResult result;
  result.task_id = id;
  result.route = task.started.route;
  result.started_at_s = task.started.started_at_s;
  result.deadline_s = task.started.deadline_s;
  result.partial_time_s = event.partial_time_s;
  result.total_time_s = event.total_time_s;
  result.fixed_unknown_outbound = event.fixed_unknown_outbound;
  result.fixed_unknown_return = event.fixed_unknown_return;
  result.moving_unknown_outbound = event.moving_unknown_outbound;
  result.moving_unknown_return = event.moving_unknown_return;
  result.mean_velocity_mps = event.mean_velocity_mps;
  result.known_obstacles = task.started.known_obstacles;
  result.end = event.end;

  Bookkeeping booking;
  try {
    validate_result(result);
    booking = book_outcome(result, task.prediction);
  } catch (const std::invalid_argument& e) {
    reject(env, RejectReason::InvalidField, "task_finished", id, "result", e.what());
    return;
  }

  FinishReport report;
  try {
    report = store_.finish_task_reporting(result, booking, config_.matching);
  } catch (const std::exception& e) {
    ++stats_.store_errors;
    log_->error("event=store_failed op=finish_task task={} error=\"{}\"", id, e.what());
    return;  // still in flight: a redelivered TaskFinished tries again
  }

  const std::optional<Prediction> prediction = task.prediction;
  const std::string robot = task.started.robot_id;
  const std::string cache_key = task.cache_key;
  const bool had_goal = task.goal.has_value();
  const std::vector<std::pair<AuxiliaryCriterion, Verdict>> replay = std::move(task.replay);
  tasks_->erase(id);
  cache_->release(cache_key);
  ended_->remember(id, Ended{env, had_goal});

  if (!report.written) {
    ++stats_.duplicates;
    log_->info("event=duplicate kind=task_finished task={} (finished in store)", id);
    republish_outcome_locked(id);
    return;
  }
  ++stats_.finished;
  metrics_->outcome_booked(label_locked(env), result.end, booking.deadline_met,
                           booking.prediction_correct);
  cache_->refresh_after_booking(env, booking, report);
  if (booking.prediction_correct && !replay.empty()) {
    learn_auxiliary(env, id, replay, booking.deadline_met);
  }

  const OutcomeMessage outcome = outcome_message(robot, env, prediction, result, booking);
  try {
    output_.publish_outcome(outcome);
    ended_->mark_published(id);
  } catch (const std::exception& e) {
    log_->error("event=publish_failed what=outcome task={} error=\"{}\"", id, e.what());
  }
  log_->info(
      "event=task_finished task={} robot={} environment={} end={} total_time_s={} "
      "deadline_met={} correct={} main_history={} auxiliary_history={}",
      id, robot, env, to_string(result.end), result.total_time_s, booking.deadline_met,
      booking.prediction_correct ? (*booking.prediction_correct ? "yes" : "no") : "n/a",
      outcome.entered_main_history, outcome.entered_auxiliary_history);
  publish_summary_locked(env);
}

void PredictionEngine::republish_outcome_locked(const std::string& task_id) {
  std::optional<TaskRow> row;
  try {
    row = store_.task(task_id);
  } catch (const std::exception& e) {
    ++stats_.store_errors;
    log_->error("event=store_failed op=task task={} error=\"{}\"", task_id, e.what());
    return;  // a redelivered finish tries again
  }
  if (!row || row->state != TaskState::Finished || !row->result) {
    ended_->mark_published(task_id);  // abandoned: its outcome went out when it was
    return;
  }
  const std::string& env = row->started.route.environment;
  Bookkeeping booking;
  try {
    booking = book_outcome(*row->result, row->prediction);
  } catch (const std::invalid_argument& e) {
    ended_->mark_published(task_id);
    log_->error("event=republish_failed task={} error=\"{}\"", task_id, e.what());
    return;
  }
  booking.prediction_correct = row->prediction_correct;  // as judged when it was booked
  const OutcomeMessage outcome =
      outcome_message(row->started.robot_id, env, row->prediction, *row->result, booking);
  try {
    output_.publish_outcome(outcome);
  } catch (const std::exception& e) {
    log_->error("event=publish_failed what=outcome task={} error=\"{}\"", task_id, e.what());
    return;
  }
  ended_->mark_published(task_id);
  ++stats_.republished;
  log_->info("event=outcome_republished task={} robot={} environment={} end={} "
             "deadline_met={} correct={}",
             task_id, outcome.robot_id, env, to_string(outcome.end), outcome.deadline_met,
             outcome.has_correctness ? (outcome.prediction_correct ? "yes" : "no") : "n/a");
  publish_summary_locked(env);
}

void PredictionEngine::learn_auxiliary(
    const std::string& environment, const std::string& task_id,
    const std::vector<std::pair<AuxiliaryCriterion, Verdict>>& replay, bool deadline_met) {
  auto a = automatic_.find(environment);
  if (a == automatic_.end()) return;  // switched to manual since the goal
  std::vector<CandidateVerdict> verdicts;
  verdicts.reserve(replay.size());
  for (const auto& [criterion, verdict] : replay) {
    if (verdict == Verdict::Unknown) return;  // LEARNING: nothing was predicted
    verdicts.push_back(CandidateVerdict{criterion, (verdict == Verdict::Meet) == deadline_met});
  }
  const AuxiliaryCriterion before = a->second.current();
  try {
    a->second.observe(verdicts);
  } catch (const std::invalid_argument& e) {
    log_->error("event=auxiliary_auto_failed environment={} task={} error=\"{}\"", environment,
                task_id, e.what());
    return;
  }
  const AuxiliaryCriterion& now = a->second.current();
  if (same_criterion(before, now)) {
    log_->debug("event=auxiliary_observed environment={} task={} current={} scores={}",
                environment, task_id, describe(now), describe_scores(a->second));
    return;
  }
  AuxiliarySetting& setting = config_.auxiliary[environment];
  setting.enabled = a->second.enabled();
  setting.criterion = now;
  ++stats_.auxiliary_switches;
  log_->info("event=auxiliary_switch environment={} task={} from={} to={} enabled={} scores={}",
             environment, task_id, describe(before), describe(now), setting.enabled,
             describe_scores(a->second));
}

// ---- agent lost ------------------------------------------------------------------------

void PredictionEngine::on_agent_lost(const std::string& robot_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  metrics_->event_received(kUnattributed);
  const std::vector<std::string> ids = tasks_->of_robot(robot_id);
  if (ids.empty()) {
    log_->info("event=agent_lost robot={} tasks_in_flight=0", robot_id);
    return;
  }
  for (const std::string& id : ids) abandon_locked(id, "agent_lost");
}

void PredictionEngine::abandon_locked(const std::string& task_id, const char* why) {
  // Its finish came (it only waited for its goal): booked, not abandoned.
  if (book_waiting_finish_locked(task_id)) return;
  InFlight* found = tasks_->find(task_id);
  if (found == nullptr) return;
  InFlight& task = *found;
  const std::string env = task.started.route.environment;
  try {
    if (!store_.abandon_task(task_id)) {
      log_->warn("event=store_refused op=abandon_task task={}", task_id);
    }
  } catch (const std::exception& e) {
    ++stats_.store_errors;
    log_->error("event=store_failed op=abandon_task task={} error=\"{}\"", task_id, e.what());
    return;
  }
  OutcomeMessage outcome;
  outcome.task_id = task_id;
  outcome.robot_id = task.started.robot_id;
  outcome.environment = env;
  outcome.mode = task.prediction ? task.prediction->mode : Mode::Learning;
  outcome.verdict = task.prediction ? task.prediction->verdict : Verdict::Unknown;
  outcome.deadline_s = task.started.deadline_s;
  outcome.end = EndReason::Abandoned;
  const std::string cache_key = task.cache_key;
  const bool had_goal = task.goal.has_value();
  log_->warn("event=task_abandoned task={} robot={} environment={} reason={}", task_id,
             task.started.robot_id, env, why);
  tasks_->erase(task_id);
  cache_->release(cache_key);
  ended_->remember(task_id, Ended{env, had_goal, true});
  ++stats_.abandoned;
  metrics_->outcome_booked(label_locked(env), EndReason::Abandoned, false, std::nullopt);
  try {
    output_.publish_outcome(outcome);
  } catch (const std::exception& e) {
    log_->error("event=publish_failed what=outcome task={} error=\"{}\"", task_id, e.what());
  }
  publish_summary_locked(env);
}

// ---- commands --------------------------------------------------------------------------

void PredictionEngine::on_auxiliary_command(const AuxiliaryCommand& command) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  const std::string env = usable_id(command.environment, config_.max_string_length)
                              ? command.environment
                              : std::string();
  metrics_->event_received(label_locked(env));
  if (auto problem = check(command, config_.max_string_length)) {
    reject(env, RejectReason::InvalidField, "auxiliary_command", "", problem->field,
           problem->reason);
    return;
  }
  if (!environment_allowed(env)) {
    reject("", RejectReason::UnknownEnvironment, "auxiliary_command", "", "environment",
           "'" + env + "' is not configured (engine.accept_unknown_environments is false)");
    return;
  }
  if (command.enabled && command.criterion.kind == CriterionKind::LatestN &&
      config_.auxiliary_max_per_trip &&
      command.criterion.latest_n > *config_.auxiliary_max_per_trip) {
    reject(env, RejectReason::InvalidField, "auxiliary_command", "", "criterion.latest_n",
           "latest_n " + std::to_string(command.criterion.latest_n) +
               " needs more records than store.auxiliary_max_per_trip keeps per trip (" +
               std::to_string(*config_.auxiliary_max_per_trip) + ")");
    return;
  }
  AuxiliarySetting setting;
  setting.enabled = command.enabled;
  setting.criterion = command.enabled ? command.criterion : AuxiliaryCriterion{};
  if (automatic_.erase(env) != 0) {
    log_->warn("event=auxiliary_auto_overridden environment={} reason=\"a command sets the "
               "criterion: manual mode from now on\"",
               env);
  }
  config_.auxiliary[env] = setting;
  environments_.insert(env);
  const std::size_t refreshed = cache_->refill(env);
  log_->info("event=auxiliary_command environment={} enabled={} criterion={} latest_n={} "
             "routes_refreshed={}",
             env, setting.enabled, to_string(setting.criterion.kind), setting.criterion.latest_n,
             refreshed);
}

std::size_t PredictionEngine::on_auxiliary_history_trimmed() {
  std::lock_guard<std::mutex> lock(mutex_);
  return cache_->refill_all();
}

void PredictionEngine::on_refused_command(const AuxiliaryCommand& command,
                                          const std::string& sender, const std::string& reason,
                                          bool log) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  const std::string env = environments_.count(command.environment) != 0
                              ? command.environment
                              : std::string(kUnattributed);
  ++stats_.rejected;
  ++rejected_[env];
  metrics_->event_received(env);
  metrics_->event_rejected(env, RejectReason::CommandsOff);
  const std::string named = command.environment.substr(0, config_.max_string_length);
  if (log) {
    log_->warn("event=rejected kind=auxiliary_command sender={} field=commands.enabled "
               "environment={} named=\"{}\" reason=\"{}\"",
               sender, env, named, reason);
  } else {
    log_->debug("event=rejected kind=auxiliary_command sender={} environment={} named=\"{}\"",
                sender, env, named);
  }
  publish_summary_locked(env);
}

void PredictionEngine::on_estimate_request(const EstimateRequest& request) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  const std::string env = usable_id(request.route.environment, config_.max_string_length)
                              ? request.route.environment
                              : std::string();
  metrics_->event_received(label_locked(env));
  if (auto problem = check(request, config_.max_string_length, config_.plausibility)) {
    reject(env, RejectReason::InvalidField, "estimate_request", request.request_id,
           problem->field, problem->reason);
    return;
  }
  EstimateReply reply;
  reply.request_id = request.request_id;
  reply.route = request.route;
  if (reply.route.obstacle_signature.empty()) {
    reply.route.obstacle_signature = obstacle_signature({});
  }
  try {
    if (auto stats = store_.route_statistics(reply.route, config_.matching)) {
      reply.statistics = *stats;
    }
  } catch (const std::exception& e) {
    ++stats_.store_errors;
    log_->error("event=store_failed op=route_statistics request={} error=\"{}\"",
                request.request_id, e.what());
    return;
  }
  try {
    output_.publish_estimate(reply);
  } catch (const std::exception& e) {
    log_->error("event=publish_failed what=estimate request={} error=\"{}\"",
                request.request_id, e.what());
  }
}

void PredictionEngine::on_undecodable(const std::string& reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.events;
  metrics_->event_received(kUnattributed);
  reject("", RejectReason::Undecodable, "sample", "", "sample", reason);
}

// ---- queries ---------------------------------------------------------------------------

EngineStats PredictionEngine::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::uint64_t PredictionEngine::rejected(const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = rejected_.find(environment);
  return it == rejected_.end() ? 0 : it->second;
}

AuxiliarySetting PredictionEngine::auxiliary_setting(const std::string& environment) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return setting_locked(environment);
}

std::size_t PredictionEngine::tasks_in_flight() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tasks_->size();
}

std::map<std::string, std::size_t> PredictionEngine::tasks_in_flight_by_environment() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tasks_->per_environment();
}

std::size_t PredictionEngine::cached_routes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return cache_->size();
}

}  // namespace punctual
