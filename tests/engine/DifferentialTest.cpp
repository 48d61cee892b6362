// Differential test of the PredictionEngine against an oracle written here from the paper
// (sections III and IV) and the rules of README's "The prediction, as implemented".
//
// Seeded random streams of one environment: 1-3 routes (one of them sometimes with a second
// known-obstacle layout on the same stations), 4-6 robots running overlapping tasks, fixed
// and moving unknown obstacles on either leg, cancelled and aborted tasks, the auxiliary
// mechanism on (latest N or all), TMO fixed, min_history 3 and a small environment capacity,
// so that LEARNING, PREDICTION and eviction all occur. Half way through, the engine is
// destroyed and a new one is built over the same store: the tasks in flight resume.
//
// The oracle computes nothing with the engine's or the core's functions (it takes from the
// core only its plain types, the names of its enums and obstacle_signature() to build route
// keys): it keeps its own main and auxiliary histories and reads a task's history when the
// task starts (paper III-A: "the history is consulted when the robot receives the indication
// of a new task, before it starts moving"), restart or not. With no matching record there is
// no PAT and no TAT: PAT, TAT, TAFO, the estimates and the slack are NaN. `reduced` means
// formula (3): a route with records, no unknown obstacle on the way out and no auxiliary
// correction (with no record no formula is applied: false). Conventions
// taken from core/Outcome.cpp, which the README does not spell out: a task that did not
// complete is neither met nor judged; an auxiliary record needs a prediction with at least
// one main-history record behind it.
//
// Every term of every published prediction and every outcome is compared (1e-6 s); each
// difference is printed with the seed, the task, the term and both values.

#include <punctual/engine/PredictionEngine.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Matching.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>
#include <punctual/store/PgHistoryStore.hpp>

#include "PgTestSupport.hpp"

namespace punctual {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
constexpr double kTolerance_s = 1e-6;
constexpr const char* kEnvironment = "diff-wh";
constexpr std::size_t kMinHistory = 3;
constexpr double kTmoPerMoving_s = 2.5;
constexpr std::size_t kTasksPerStream = 250;
constexpr std::size_t kShownPerTerm = 3;

// ---- seeded randomness (own arithmetic on mt19937_64, the same on every library) --------

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  double unit() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  int integer(int lo, int hi) {
    return lo + static_cast<int>(gen_() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool chance(double p) { return unit() < p; }
  double normal(double mean, double sd) {
    const double u1 = std::max(unit(), 1e-300);
    const double u2 = unit();
    return mean + sd * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  std::mt19937_64 gen_;
};

// ---- the generated stream ---------------------------------------------------------------

// One known-obstacle layout of a route: a main-history route of its own; layouts of the same
// route share their stations (and so their auxiliary history).
struct Layout {
  RouteKey key;
  std::vector<Point> known;
  double pt_mean_s = 0.0;
  double rt_mean_s = 0.0;
};

struct TaskSpec {
  std::string id;
  std::string robot;
  std::size_t layout = 0;
  std::int64_t start_ms = 0;  ///< robot-clock epoch, milliseconds (exact in the store)
  double deadline_s = 0.0;
  bool reaches_goal = true;
  std::int64_t goal_ms = 0;    ///< after the start
  std::int64_t finish_ms = 0;  ///< after the start
  EndReason end = EndReason::Completed;
  int fixed_out = 0;
  int moving_out = 0;
  int fixed_ret = 0;
  int moving_ret = 0;
  double moving_avoidance_out_s = 0.0;

  double started_at_s() const { return static_cast<double>(start_ms) / 1000.0; }
  double cet_s() const { return static_cast<double>(goal_ms) / 1000.0; }
  double partial_s() const { return reaches_goal ? cet_s() : 0.0; }
  double total_s() const { return static_cast<double>(finish_ms) / 1000.0; }
};

enum class Kind { Finish = 0, Goal = 1, Start = 2 };  // order at equal times

struct Event {
  std::int64_t at_ms = 0;
  Kind kind = Kind::Start;
  std::size_t task = 0;
};

struct Scenario {
  std::uint64_t seed = 0;
  std::int64_t capacity = 0;
  int latest_n = 0;
  std::vector<Layout> layouts;
  std::vector<TaskSpec> tasks;
  std::vector<Event> events;
};

Scenario generate(std::uint64_t seed) {
  Rng rng(seed);
  Scenario sc;
  sc.seed = seed;
  sc.capacity = rng.integer(6, 10);
  sc.latest_n = rng.integer(2, 5);

  const int routes = rng.integer(1, 3);
  for (int r = 0; r < routes; ++r) {
    Layout base;
    base.key.environment = kEnvironment;
    base.key.home = Station{"dock-" + std::to_string(r), Point{5.0 * r, 0.0}};
    base.key.goal = Station{"shelf-" + std::to_string(r), Point{20.0 + 7.0 * r, 10.0 + 3.0 * r}};
    if (r > 0) base.known = {Point{3.0 + r, 4.0}, Point{9.5, 2.0 * r}};
    base.pt_mean_s = rng.uniform(25.0, 45.0);
    base.rt_mean_s = base.pt_mean_s * rng.uniform(0.9, 1.1);
    base.key.obstacle_signature = obstacle_signature(base.known);
    sc.layouts.push_back(base);
    if (r == routes - 1 && rng.chance(0.7)) {
      // A shelf moved: the same stations, another main-history route, the same auxiliary one.
      Layout moved = base;
      moved.known.push_back(Point{12.0, 6.5});
      moved.key.obstacle_signature = obstacle_signature(moved.known);
      moved.pt_mean_s += 1.5;
      moved.rt_mean_s += 1.0;
      sc.layouts.push_back(moved);
    }
  }

  const int robots = rng.integer(4, 6);
  std::vector<std::int64_t> free_at(static_cast<std::size_t>(robots), 0);
  // Which way the environment drifts between the way out and back, by third of the stream:
  // one way, not at all, the other way (so that "all" too sees every majority class).
  const int first_drift = rng.chance(0.5) ? 1 : -1;
  const int bias[3] = {first_drift, 0, -first_drift};
  const char* prefixes[] = {"A", "b", "C", "d"};  // bytewise and locale orders differ

  std::int64_t clock_ms =
      1'700'000'000'000LL + static_cast<std::int64_t>(seed % 1000) * 86'400'000LL;
  for (std::size_t i = 0; i < kTasksPerStream; ++i) {
    TaskSpec t;
    t.id = fmt::format("{}-{:04d}", prefixes[rng.integer(0, 3)], i);
    // A wave of robots sent to the same shelf at the same instant: latest N breaks the
    // ties of start times by task id.
    const bool wave = i > 0 && rng.chance(0.15);
    if (!wave) clock_ms += rng.integer(0, 20'000);
    std::vector<int> idle;
    for (int r = 0; r < robots; ++r) {
      if (free_at[static_cast<std::size_t>(r)] <= clock_ms) idle.push_back(r);
    }
    if (idle.empty()) {
      clock_ms = *std::min_element(free_at.begin(), free_at.end());
      for (int r = 0; r < robots; ++r) {
        if (free_at[static_cast<std::size_t>(r)] <= clock_ms) idle.push_back(r);
      }
    }
    const int robot =
        idle[static_cast<std::size_t>(rng.integer(0, static_cast<int>(idle.size()) - 1))];
    t.robot = "robot-" + std::to_string(robot);
    t.start_ms = clock_ms;
    t.layout = static_cast<std::size_t>(rng.integer(0, static_cast<int>(sc.layouts.size()) - 1));
    if (t.layout + 1 == sc.layouts.size() && sc.layouts.size() > static_cast<std::size_t>(routes) &&
        rng.chance(0.5)) {
      t.layout -= 1;  // the moved layout is the rarer one
    }
    if (wave && sc.tasks.back().start_ms == clock_ms) t.layout = sc.tasks.back().layout;
    const Layout& lay = sc.layouts[t.layout];

    if (!rng.chance(0.45)) {
      const int drift = bias[std::min<std::size_t>(2, i * 3 / kTasksPerStream)];
      const bool follows = rng.chance(0.7);
      // Fewer obstacles on the way back needs some on the way out.
      t.fixed_out = (follows && drift < 0) || rng.chance(0.5) ? rng.integer(1, 2) : 0;
      t.moving_out = rng.chance(0.6) ? 0 : rng.integer(1, 2);
      const int delta = follows ? drift : rng.integer(-1, 2);
      t.fixed_ret = std::max(0, t.fixed_out + delta);
      t.moving_ret = rng.chance(0.3) ? 1 : 0;
      if (t.fixed_out + t.moving_out + t.fixed_ret + t.moving_ret == 0) t.moving_ret = 1;
      t.moving_avoidance_out_s = t.moving_out * rng.uniform(0.5, 4.0);
    }
    const double pt_s =
        std::max(5.0, rng.normal(lay.pt_mean_s, 1.5) + 5.5 * t.fixed_out + 2.0 * t.moving_out);
    const double rt_s =
        std::max(5.0, rng.normal(lay.rt_mean_s, 1.5) + 5.5 * t.fixed_ret + 2.0 * t.moving_ret);
    t.goal_ms = std::llround(pt_s * 1000.0);
    const std::int64_t return_ms = std::llround(rt_s * 1000.0);
    t.finish_ms = t.goal_ms + return_ms;
    const double expected_s = lay.pt_mean_s + lay.rt_mean_s;
    const double dl_s = rng.chance(0.03) ? rng.uniform(0.3, 0.8) * lay.pt_mean_s
                                         : rng.uniform(0.92, 1.3) * expected_s;
    t.deadline_s = static_cast<double>(std::llround(dl_s * 1000.0)) / 1000.0;

    const double end = rng.unit();
    if (end < 0.03) {
      t.end = EndReason::Cancelled;  // before the goal: no prediction
      t.reaches_goal = false;
      t.finish_ms = rng.integer(1000, static_cast<int>(t.goal_ms) - 1);
      t.fixed_ret = 0;
      t.moving_ret = 0;
    } else if (end < 0.07) {
      t.end = rng.chance(0.5) ? EndReason::Cancelled : EndReason::Aborted;  // on the way back
      t.finish_ms = t.goal_ms + rng.integer(1, static_cast<int>(return_ms) - 1);
    }
    free_at[static_cast<std::size_t>(robot)] = t.start_ms + t.finish_ms + rng.integer(1000, 4000);
    sc.tasks.push_back(t);
  }

  for (std::size_t i = 0; i < sc.tasks.size(); ++i) {
    const TaskSpec& t = sc.tasks[i];
    sc.events.push_back(Event{t.start_ms, Kind::Start, i});
    if (t.reaches_goal) sc.events.push_back(Event{t.start_ms + t.goal_ms, Kind::Goal, i});
    sc.events.push_back(Event{t.start_ms + t.finish_ms, Kind::Finish, i});
  }
  std::sort(sc.events.begin(), sc.events.end(), [](const Event& a, const Event& b) {
    return std::tie(a.at_ms, a.kind, a.task) < std::tie(b.at_ms, b.kind, b.task);
  });

  return sc;
}

// ---- the oracle -------------------------------------------------------------------------

struct MainRecord {
  std::string task_id;
  RouteKey route;
  double pt_s = 0.0;
  double tt_s = 0.0;
};

struct AuxRecord {
  std::string task_id;
  std::string environment;
  std::string home;
  std::string goal;
  double started_at_s = 0.0;
  int dif_obstacles = 0;
  double dif_time_s = 0.0;
};

struct ExpectedOutcome {
  bool deadline_met = false;
  bool has_correctness = false;
  bool prediction_correct = false;
  bool entered_main = false;
  bool entered_auxiliary = false;
  bool verdict_borderline = false;  ///< |slack| within the tolerance: either verdict is right
};

struct Snapshot {
  std::vector<MainRecord> main;
  std::vector<AuxRecord> auxiliary;  ///< already selected by the criterion
};

class Oracle {
 public:
  Oracle(const Scenario& sc, CriterionKind criterion) : sc_(sc), criterion_(criterion) {}

  void start(std::size_t task) {
    const TaskSpec& t = sc_.tasks[task];
    const RouteKey& route = sc_.layouts[t.layout].key;
    Snapshot s;
    for (const MainRecord& r : main_) {
      if (r.route.environment == route.environment && r.route.home.name == route.home.name &&
          r.route.goal.name == route.goal.name &&
          r.route.obstacle_signature == route.obstacle_signature) {
        s.main.push_back(r);
      }
    }
    for (const AuxRecord& r : auxiliary_) {
      if (r.environment == route.environment && r.home == route.home.name &&
          r.goal == route.goal.name) {
        s.auxiliary.push_back(r);
      }
    }
    std::sort(s.auxiliary.begin(), s.auxiliary.end(), [](const AuxRecord& a, const AuxRecord& b) {
      if (a.started_at_s != b.started_at_s) return a.started_at_s > b.started_at_s;
      return a.task_id < b.task_id;  // std::string compares bytewise
    });
    if (criterion_ == CriterionKind::LatestN &&
        s.auxiliary.size() > static_cast<std::size_t>(sc_.latest_n)) {
      const auto n = static_cast<std::size_t>(sc_.latest_n);
      if (s.auxiliary[n - 1].started_at_s == s.auxiliary[n].started_at_s) ++ties_at_cut_;
      s.auxiliary.resize(static_cast<std::size_t>(sc_.latest_n));
    }
    snapshots_[task] = std::move(s);
  }

  const Prediction& goal(std::size_t task) {
    const TaskSpec& t = sc_.tasks[task];
    const Snapshot& s = snapshots_.at(task);
    Prediction p;
    p.deadline_s = t.deadline_s;
    p.cet_s = t.cet_s();
    p.min_history = kMinHistory;
    p.history_count = s.main.size();
    p.remaining_s = t.deadline_s - t.cet_s();
    if (s.main.empty()) {
      p.pat_s = kNaN;
      p.tat_s = kNaN;
    } else {
      double pt = 0.0, tt = 0.0;
      for (const MainRecord& r : s.main) {
        pt += r.pt_s;
        tt += r.tt_s;
      }
      p.pat_s = pt / static_cast<double>(s.main.size());
      p.tat_s = tt / static_cast<double>(s.main.size());
    }
    // TAFO (2) only for fixed unknown obstacles on the way out; moving ones get TMO. With no
    // record there is no PAT, so no TAFO either.
    const double tafo_formula = s.main.empty()    ? kNaN
                                : t.fixed_out > 0 ? t.cet_s() - p.pat_s
                                                  : 0.0;
    p.tmo_s = kTmoPerMoving_s * t.moving_out;

    // The majority rule over the records selected at the task's start.
    p.criterion = criterion_;
    p.auxiliary_count = s.auxiliary.size();
    std::size_t more = 0, same = 0, fewer = 0;
    double more_sum = 0.0, fewer_sum = 0.0;
    for (const AuxRecord& r : s.auxiliary) {
      if (r.dif_obstacles > 0) {
        ++more;
        more_sum += r.dif_time_s;
      } else if (r.dif_obstacles < 0) {
        ++fewer;
        fewer_sum += r.dif_time_s;
      } else {
        ++same;
      }
    }
    p.auxiliary_correction_s = 0.0;
    if (s.auxiliary.empty()) {
      p.auxiliary_class = MajorityClass::Empty;
    } else if (more > same && more > fewer) {
      p.auxiliary_class = MajorityClass::More;
      p.auxiliary_correction_s = more_sum / static_cast<double>(more);
    } else if (fewer > same && fewer > more) {
      p.auxiliary_class = MajorityClass::Fewer;
      p.auxiliary_correction_s = fewer_sum / static_cast<double>(fewer);
    } else if (same > more && same > fewer) {
      p.auxiliary_class = MajorityClass::Same;
    } else {
      p.auxiliary_class = MajorityClass::Tie;
    }
    const bool corrected =
        p.auxiliary_class == MajorityClass::More || p.auxiliary_class == MajorityClass::Fewer;

    p.tafo_formula_s = tafo_formula;
    p.tafo_s = tafo_formula + p.auxiliary_correction_s;
    p.estimated_return_base_s = p.tat_s - p.pat_s + tafo_formula + p.tmo_s;
    p.estimated_return_s = p.estimated_return_base_s + p.auxiliary_correction_s;
    p.slack_s = p.remaining_s - p.estimated_return_s;
    // (3) applied: a route with records, nothing met on the way out, nothing added by the
    // majority rule. With no record no formula is applied at all.
    p.reduced = !s.main.empty() && t.fixed_out == 0 && t.moving_out == 0 && !corrected;
    if (s.main.size() >= kMinHistory) {
      p.mode = Mode::Prediction;
      p.verdict = p.slack_s >= 0.0 ? Verdict::Meet : Verdict::Miss;
    } else {
      p.mode = Mode::Learning;
      p.verdict = Verdict::Unknown;
    }
    p.formula_verdict = p.verdict;
    ++(p.mode == Mode::Prediction ? predicting_ : learning_);
    if (corrected) ++corrected_;
    ++classes_[static_cast<std::size_t>(p.auxiliary_class)];
    if (s.main.empty()) ++without_history_;
    // Would the history at the goal have been another? Then the stream tests the read time.
    if (history_changed_since_start(task)) ++history_changed_while_running_;
    predictions_[task] = p;
    return predictions_[task];
  }

  ExpectedOutcome finish(std::size_t task) {
    const TaskSpec& t = sc_.tasks[task];
    const auto prediction = predictions_.find(task);
    const bool predicted = prediction != predictions_.end();
    ExpectedOutcome o;
    const bool completed = t.end == EndReason::Completed;
    // Outcome.cpp's convention: a task that did not complete is neither met nor judged.
    o.deadline_met = completed && t.total_s() <= t.deadline_s;
    const bool unknown_met = t.fixed_out + t.moving_out + t.fixed_ret + t.moving_ret > 0;
    if (completed && !unknown_met) {
      main_.push_back(MainRecord{t.id, sc_.layouts[t.layout].key, t.partial_s(), t.total_s()});
      if (static_cast<std::int64_t>(main_.size()) > sc_.capacity) {
        main_.erase(main_.begin());
        ++evictions_;
      }
      o.entered_main = true;
    } else if (completed && predicted && prediction->second.history_count > 0) {
      const RouteKey& route = sc_.layouts[t.layout].key;
      AuxRecord r;
      r.task_id = t.id;
      r.environment = route.environment;
      r.home = route.home.name;
      r.goal = route.goal.name;
      r.started_at_s = t.started_at_s();
      r.dif_obstacles = t.fixed_ret - t.fixed_out;
      r.dif_time_s = (t.total_s() - t.partial_s()) - prediction->second.estimated_return_base_s;
      auxiliary_.push_back(r);
      o.entered_auxiliary = true;
    }
    if (completed && predicted && prediction->second.mode == Mode::Prediction) {
      o.has_correctness = true;
      o.prediction_correct = (prediction->second.verdict == Verdict::Meet) == o.deadline_met;
      o.verdict_borderline = std::fabs(prediction->second.slack_s) <= kTolerance_s;
    }
    return o;
  }

  /// True when the task would read another history now than at its start.
  bool history_changed_since_start(std::size_t task) {
    const Snapshot& s = snapshots_.at(task);
    const Snapshot now = probe(task);
    auto same_main = [](const MainRecord& a, const MainRecord& b) {
      return a.task_id == b.task_id;
    };
    auto same_aux = [](const AuxRecord& a, const AuxRecord& b) { return a.task_id == b.task_id; };
    return !std::equal(s.main.begin(), s.main.end(), now.main.begin(), now.main.end(), same_main) ||
           !std::equal(s.auxiliary.begin(), s.auxiliary.end(), now.auxiliary.begin(),
                       now.auxiliary.end(), same_aux);
  }

  std::size_t ties_at_cut() const { return ties_at_cut_; }
  std::size_t without_history() const { return without_history_; }
  /// Predictions per majority class, "empty=.. same=.. more=.. fewer=.. tie=..".
  std::string classes() const {
    std::string text;
    for (MajorityClass c : {MajorityClass::Empty, MajorityClass::Same, MajorityClass::More,
                            MajorityClass::Fewer, MajorityClass::Tie}) {
      text += fmt::format("{}{}={}", text.empty() ? "" : " ", to_string(c),
                          classes_[static_cast<std::size_t>(c)]);
    }
    return text;
  }
  std::size_t evictions() const { return evictions_; }
  std::size_t learning() const { return learning_; }
  std::size_t predicting() const { return predicting_; }
  std::size_t corrected() const { return corrected_; }
  std::size_t history_changed_while_running() const { return history_changed_while_running_; }
  std::size_t auxiliary_size() const { return auxiliary_.size(); }

 private:
  // The snapshot the task would take now (for the coverage count only).
  Snapshot probe(std::size_t task) {
    Snapshot keep = std::move(snapshots_[task]);
    const std::size_t ties = ties_at_cut_;
    start(task);
    ties_at_cut_ = ties;
    Snapshot now = std::move(snapshots_[task]);
    snapshots_[task] = std::move(keep);
    return now;
  }

  const Scenario& sc_;
  CriterionKind criterion_;
  std::vector<MainRecord> main_;  ///< insertion order, the environment's capacity
  std::vector<AuxRecord> auxiliary_;
  std::map<std::size_t, Snapshot> snapshots_;
  std::map<std::size_t, Prediction> predictions_;
  std::size_t evictions_ = 0;
  std::size_t learning_ = 0;
  std::size_t predicting_ = 0;
  std::size_t corrected_ = 0;
  std::size_t history_changed_while_running_ = 0;
  std::size_t ties_at_cut_ = 0;
  std::size_t without_history_ = 0;
  std::size_t classes_[5] = {};
};

// ---- what the engine publishes ----------------------------------------------------------

class CollectingSink : public ServiceOutputSink {
 public:
  struct Published {
    PredictionMessage message;
    bool during_resume = false;
  };
  void publish_prediction(const PredictionMessage& m) override {
    predictions.push_back(Published{m, resuming});
  }
  void publish_outcome(const OutcomeMessage& m) override { outcomes.push_back(m); }
  void publish_summary(const EnvironmentSummary&) override {}
  void publish_estimate(const EstimateReply&) override {}

  bool resuming = false;
  std::vector<Published> predictions;
  std::vector<OutcomeMessage> outcomes;
};

// ---- comparison -------------------------------------------------------------------------

std::string show(double v) { return std::isnan(v) ? "NaN" : fmt::format("{:.9f}", v); }

class Mismatches {
 public:
  explicit Mismatches(std::string context) : context_(std::move(context)) {}

  void add(const std::string& task, const std::string& term, const std::string& expected,
           const std::string& actual) {
    // The first few of every term, so that one frequent term does not hide the others.
    if (++by_term_[term] <= kShownPerTerm) {
      lines_.push_back(fmt::format("{} task={} term={} oracle={} engine={}", context_, task, term,
                                   expected, actual));
    }
    ++total_;
  }
  void time(const std::string& task, const char* term, double expected, double actual) {
    const bool same = (std::isnan(expected) && std::isnan(actual)) ||
                      (!std::isnan(expected) && !std::isnan(actual) &&
                       std::fabs(expected - actual) <= kTolerance_s);
    if (!same) add(task, term, show(expected), show(actual));
  }
  template <typename T>
  void value(const std::string& task, const char* term, const T& expected, const T& actual) {
    if (!(expected == actual))
      add(task, term, fmt::format("{}", expected), fmt::format("{}", actual));
  }
  void flag(const std::string& task, const char* term, bool expected, bool actual) {
    if (expected != actual) add(task, term, expected ? "true" : "false", actual ? "true" : "false");
  }

  std::size_t total() const { return total_; }
  std::string report() const {
    std::ostringstream s;
    s << context_ << ": " << total_ << " differences; by term:";
    for (const auto& [term, n] : by_term_) s << ' ' << term << '=' << n;
    s << "\nfirst ones:";
    for (const std::string& l : lines_) s << "\n  " << l;
    return s.str();
  }

 private:
  std::string context_;
  std::map<std::string, std::size_t> by_term_;
  std::vector<std::string> lines_;
  std::size_t total_ = 0;
};

void compare(Mismatches& m, const std::string& task, const Prediction& e, const Prediction& a) {
  m.value(task, "mode", std::string(to_string(e.mode)), std::string(to_string(a.mode)));
  const bool borderline = e.mode == Mode::Prediction && std::fabs(e.slack_s) <= kTolerance_s;
  if (!borderline) {
    m.value(task, "verdict", std::string(to_string(e.verdict)), std::string(to_string(a.verdict)));
    m.value(task, "formula_verdict", std::string(to_string(e.formula_verdict)),
            std::string(to_string(a.formula_verdict)));
  }
  m.value(task, "history_count", e.history_count, a.history_count);
  m.value(task, "min_history", e.min_history, a.min_history);
  m.time(task, "deadline_s", e.deadline_s, a.deadline_s);
  m.time(task, "cet_s", e.cet_s, a.cet_s);
  m.time(task, "pat_s", e.pat_s, a.pat_s);
  m.time(task, "tat_s", e.tat_s, a.tat_s);
  m.time(task, "tafo_s", e.tafo_s, a.tafo_s);
  m.time(task, "tmo_s", e.tmo_s, a.tmo_s);
  m.time(task, "remaining_s", e.remaining_s, a.remaining_s);
  m.time(task, "estimated_return_s", e.estimated_return_s, a.estimated_return_s);
  m.time(task, "estimated_return_base_s", e.estimated_return_base_s, a.estimated_return_base_s);
  m.time(task, "slack_s", e.slack_s, a.slack_s);
  m.flag(task, "reduced", e.reduced, a.reduced);
  m.value(task, "criterion", std::string(to_string(e.criterion)),
          std::string(to_string(a.criterion)));
  m.value(task, "auxiliary_class", std::string(to_string(e.auxiliary_class)),
          std::string(to_string(a.auxiliary_class)));
  m.value(task, "auxiliary_count", e.auxiliary_count, a.auxiliary_count);
  m.time(task, "auxiliary_correction_s", e.auxiliary_correction_s, a.auxiliary_correction_s);
}

// A republished prediction against the first one of the same task (engine against engine).
void compare_republished(Mismatches& m, const std::string& task, const Prediction& first,
                         const Prediction& again) {
  const std::string label = task + "(republished)";
  compare(m, label, first, again);
  m.value(label, "verdict", std::string(to_string(first.verdict)),
          std::string(to_string(again.verdict)));
}

// ---- the run ----------------------------------------------------------------------------

enum class StoreKind { Memory, Postgres };

struct RunParam {
  StoreKind store;
  CriterionKind criterion;
  std::uint64_t seed;
};

std::string describe(const RunParam& p) {
  return fmt::format("{}_{}_seed{}", p.store == StoreKind::Memory ? "memory" : "pg",
                     to_string(p.criterion), p.seed);
}

std::string param_name(const ::testing::TestParamInfo<RunParam>& info) {
  return describe(info.param);
}

// For gtest's listing (and so ctest's test names).
[[maybe_unused]] void PrintTo(const RunParam& p, std::ostream* os) { *os << describe(p); }

class DifferentialTest : public ::testing::TestWithParam<RunParam> {};

TEST_P(DifferentialTest, EveryPublishedTermMatchesTheOracle) {
  const RunParam param = GetParam();
  test::TestDatabase* db = nullptr;
  if (param.store == StoreKind::Postgres) {
    PUNCTUAL_NEED_PG(pg);
    db = pg;
    test::reset_shared_database();
  }
  const Scenario sc = generate(param.seed);
  const std::string criterion_name = param.criterion == CriterionKind::LatestN
                                         ? fmt::format("latest_n({})", sc.latest_n)
                                         : std::string(to_string(param.criterion));
  const std::string context =
      fmt::format("seed={} store={} criterion={}", param.seed,
                  param.store == StoreKind::Memory ? "memory" : "pg", criterion_name);
  SCOPED_TRACE(context);

  auto open_store = [&]() -> std::unique_ptr<HistoryStore> {
    if (param.store == StoreKind::Memory) return std::make_unique<MemoryHistoryStore>();
    PgStoreConfig pg;
    pg.conninfo = db->conninfo();
    return std::make_unique<PgHistoryStore>(pg);
  };
  std::unique_ptr<HistoryStore> store = open_store();
  Environment env;
  env.id = kEnvironment;
  env.time_zone = "UTC";
  env.history_capacity = sc.capacity;
  store->put_environment(env);

  EngineConfig config;
  config.environments = {kEnvironment};
  config.prediction.min_history = kMinHistory;
  config.prediction.tmo_policy = TmoPolicy::Fixed;
  config.prediction.tmo_per_moving_obstacle_s = kTmoPerMoving_s;
  config.history_read = HistoryRead::TaskStart;
  AuxiliarySetting aux;
  aux.enabled = true;
  aux.mode = AuxiliaryMode::Manual;
  aux.criterion.kind = param.criterion;
  aux.criterion.latest_n = sc.latest_n;
  config.auxiliary[kEnvironment] = aux;

  auto logger = std::make_shared<spdlog::logger>("differential",
                                                 std::make_shared<spdlog::sinks::null_sink_mt>());
  logger->set_level(spdlog::level::off);

  CollectingSink sink;
  auto engine = std::make_unique<PredictionEngine>(*store, sink, config, logger);
  Oracle oracle(sc, param.criterion);
  Mismatches m(context);

  std::map<std::string, Prediction> first;  // task -> its one prediction
  std::set<std::size_t> started;            // in flight
  std::set<std::size_t> at_goal;            // in flight past the goal
  std::size_t resumed_before_goal = 0, resumed_at_goal = 0;
  std::size_t resumed_changed = 0;  // resumed before the goal, history changed since the start
  std::size_t seen_predictions = 0, seen_outcomes = 0;

  // The restart: half way, once a task is in flight past its goal and one before it whose
  // history changed since it started (so that reading at the restart would differ).
  std::size_t restart_at = sc.events.size();
  for (std::size_t k = 0; k < sc.events.size(); ++k) {
    bool restart_now = false;
    if (restart_at == sc.events.size() && k >= sc.events.size() / 2) {
      bool changed_before_goal = false;
      for (std::size_t t : started) {
        if (at_goal.count(t) == 0 && oracle.history_changed_since_start(t))
          changed_before_goal = true;
      }
      restart_now = (changed_before_goal && !at_goal.empty()) || k >= sc.events.size() * 3 / 4;
    }
    if (restart_now) {
      restart_at = k;
      const std::size_t in_flight = started.size();
      engine.reset();
      if (param.store == StoreKind::Postgres) {
        store.reset();  // a new process: a new connection to the same database
        store = open_store();
      }
      sink.resuming = true;
      engine = std::make_unique<PredictionEngine>(*store, sink, config, logger);
      sink.resuming = false;
      EXPECT_EQ(engine->tasks_in_flight(), in_flight) << context;
      resumed_at_goal = at_goal.size();
      resumed_before_goal = in_flight - at_goal.size();
      for (std::size_t t : started) {
        if (at_goal.count(t) == 0 && oracle.history_changed_since_start(t)) ++resumed_changed;
      }
      std::set<std::string> republished;
      for (std::size_t i = seen_predictions; i < sink.predictions.size(); ++i) {
        const auto& p = sink.predictions[i];
        if (!p.during_resume) continue;
        const std::string& id = p.message.task_id;
        if (!republished.insert(id).second) m.add(id, "republished_count", "1", ">1");
        auto f = first.find(id);
        if (f == first.end()) {
          m.add(id, "republished_without_first", "none", "published");
          continue;
        }
        compare_republished(m, id, f->second, p.message.prediction);
      }
      for (std::size_t t : at_goal) {
        if (republished.count(sc.tasks[t].id) == 0) {
          m.add(sc.tasks[t].id, "republished_count", "1", "0");
        }
      }
      seen_predictions = sink.predictions.size();
    }

    const Event& e = sc.events[k];
    const TaskSpec& t = sc.tasks[e.task];
    const Layout& lay = sc.layouts[t.layout];
    std::optional<Prediction> expected_prediction;
    std::optional<ExpectedOutcome> expected_outcome;
    switch (e.kind) {
      case Kind::Start: {
        oracle.start(e.task);
        started.insert(e.task);
        TaskStarted s;
        s.task_id = t.id;
        s.robot_id = t.robot;
        s.route = lay.key;
        s.known_obstacles = lay.known;
        s.deadline_s = t.deadline_s;
        s.started_at_s = t.started_at_s();
        engine->on_task_started(s);
        break;
      }
      case Kind::Goal: {
        expected_prediction = oracle.goal(e.task);
        at_goal.insert(e.task);
        GoalReached g;
        g.task_id = t.id;
        g.robot_id = t.robot;
        g.cet_s = t.cet_s();
        g.fixed_unknown_outbound = t.fixed_out;
        g.moving_unknown_outbound = t.moving_out;
        g.moving_avoidance_outbound_s = t.moving_avoidance_out_s;
        g.mean_velocity_outbound_mps = 0.8;
        engine->on_goal_reached(g);
        break;
      }
      case Kind::Finish: {
        expected_outcome = oracle.finish(e.task);
        at_goal.erase(e.task);
        started.erase(e.task);
        TaskFinished f;
        f.task_id = t.id;
        f.robot_id = t.robot;
        f.partial_time_s = t.partial_s();
        f.total_time_s = t.total_s();
        f.fixed_unknown_outbound = t.fixed_out;
        f.fixed_unknown_return = t.fixed_ret;
        f.moving_unknown_outbound = t.moving_out;
        f.moving_unknown_return = t.moving_ret;
        f.mean_velocity_mps = 0.8;
        f.end = t.end;
        engine->on_task_finished(f);
        break;
      }
    }

    // Exactly what this event should have published, nothing else.
    std::size_t predictions_now = 0;
    for (std::size_t i = seen_predictions; i < sink.predictions.size(); ++i) {
      const PredictionMessage& p = sink.predictions[i].message;
      if (p.task_id != t.id || !expected_prediction) {
        m.add(p.task_id, "unexpected_prediction", "none", fmt::format("after event {}", k));
        continue;
      }
      ++predictions_now;
      if (!first.emplace(p.task_id, p.prediction).second) {
        m.add(p.task_id, "prediction_count", "1", ">1");
      }
      m.value(p.task_id, "robot_id", t.robot, p.robot_id);
      m.value(p.task_id, "environment", std::string(kEnvironment), p.environment);
      compare(m, p.task_id, *expected_prediction, p.prediction);
    }
    if (expected_prediction && predictions_now != 1) {
      m.add(t.id, "prediction_count", "1", std::to_string(predictions_now));
    }
    seen_predictions = sink.predictions.size();

    std::size_t outcomes_now = 0;
    for (std::size_t i = seen_outcomes; i < sink.outcomes.size(); ++i) {
      const OutcomeMessage& o = sink.outcomes[i];
      if (o.task_id != t.id || !expected_outcome) {
        m.add(o.task_id, "unexpected_outcome", "none", fmt::format("after event {}", k));
        continue;
      }
      ++outcomes_now;
      const ExpectedOutcome& x = *expected_outcome;
      m.flag(o.task_id, "deadline_met", x.deadline_met, o.deadline_met);
      m.flag(o.task_id, "has_correctness", x.has_correctness, o.has_correctness);
      if (!x.verdict_borderline) {
        m.flag(o.task_id, "prediction_correct", x.prediction_correct, o.prediction_correct);
      }
      m.flag(o.task_id, "entered_main_history", x.entered_main, o.entered_main_history);
      m.flag(o.task_id, "entered_auxiliary_history", x.entered_auxiliary,
             o.entered_auxiliary_history);
      m.value(o.task_id, "end", std::string(to_string(t.end)), std::string(to_string(o.end)));
    }
    if (expected_outcome && outcomes_now != 1) {
      m.add(t.id, "outcome_count", "1", std::to_string(outcomes_now));
    }
    seen_outcomes = sink.outcomes.size();
  }

  // One prediction per task that reached its goal, none for the others.
  std::size_t reached = 0;
  for (const TaskSpec& t : sc.tasks) {
    if (t.reaches_goal) ++reached;
    if (t.reaches_goal != (first.count(t.id) == 1)) {
      m.add(t.id, "prediction_count", t.reaches_goal ? "1" : "0",
            std::to_string(first.count(t.id)));
    }
  }
  EXPECT_EQ(first.size(), reached) << context;
  EXPECT_EQ(engine->tasks_in_flight(), 0U) << context;

  // The stream must exercise what it claims to.
  EXPECT_GT(oracle.learning(), 0U) << context;
  EXPECT_GT(oracle.predicting(), kTasksPerStream / 3) << context;
  EXPECT_GT(oracle.evictions(), 0U) << context;
  EXPECT_GT(oracle.corrected(), 0U) << context << ": no More or Fewer majority";
  EXPECT_GT(oracle.history_changed_while_running(), 0U) << context;
  EXPECT_LT(restart_at, sc.events.size()) << context;
  EXPECT_GT(resumed_before_goal, 0U) << context;
  EXPECT_GT(resumed_changed, 0U) << context;
  EXPECT_GT(resumed_at_goal, 0U) << context;

  if (m.total() != 0) ADD_FAILURE() << m.report();
  std::printf(
      "%s: %zu tasks, %zu predictions (%zu learning, %zu with no record), %zu "
      "evictions, %zu auxiliary records, majority classes %s, %zu tasks whose history changed "
      "while they ran, "
      "%zu latest-N cuts between equal start times, restart before event %zu of %zu "
      "with %zu tasks before the goal (%zu whose history changed since their start) "
      "and %zu past it, %zu differences\n",
      context.c_str(), sc.tasks.size(), first.size(), oracle.learning(), oracle.without_history(),
      oracle.evictions(), oracle.auxiliary_size(), oracle.classes().c_str(),
      oracle.history_changed_while_running(), oracle.ties_at_cut(), restart_at, sc.events.size(),
      resumed_before_goal, resumed_changed, resumed_at_goal, m.total());
}

// Three seeds in memory, two on PostgreSQL (a few seconds each there), per criterion.
std::vector<RunParam> runs() {
  std::vector<RunParam> r;
  for (CriterionKind c : {CriterionKind::LatestN, CriterionKind::All}) {
    for (std::uint64_t seed : {1U, 2U, 3U}) r.push_back(RunParam{StoreKind::Memory, c, seed});
    for (std::uint64_t seed : {1U, 2U}) r.push_back(RunParam{StoreKind::Postgres, c, seed});
  }
  return r;
}

INSTANTIATE_TEST_SUITE_P(Streams, DifferentialTest, ::testing::ValuesIn(runs()), param_name);

}  // namespace
}  // namespace punctual
