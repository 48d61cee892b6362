// The engine's route cache after a finish: once the environment's history is full, a
// finish reads again only the routes whose records changed (the store says which), and
// every prediction is the one a full reload of every cached route gives. Compiled into
// punctual_engine_tests over MemoryHistoryStore and, with PUNCTUAL_ROUTE_REFRESH_PG, into
// punctual_engine_differential_tests over PgHistoryStore (a database per engine).

#include <punctual/engine/PredictionEngine.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Matching.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "EngineTestSupport.hpp"

#ifdef PUNCTUAL_ROUTE_REFRESH_PG
#include <punctual/store/PgHistoryStore.hpp>

#include "PgTestSupport.hpp"
#endif

namespace punctual {
namespace {

using test::CountingStore;
using test::RecordingOutputSink;

// A store that cannot say which routes a finish changed: the interface's default, which
// reads the history's size before and after and, at capacity, has every cached route of
// the environment read again (the engine's refresh before the store reported changes).
class FullReloadStore : public CountingStore {
 public:
  using CountingStore::CountingStore;
  FinishReport finish_task_reporting(const TaskResult& r, const Bookkeeping& b,
                                     const MatchingRule& m) override {
    return HistoryStore::finish_task_reporting(r, b, m);
  }
};

RouteKey route_to(int goal) {
  RouteKey r;
  r.environment = "wh-a";
  r.home = Station{"dock", Point{0.0, 0.0}};
  r.goal = Station{"shelf-" + std::to_string(goal), Point{10.0 + 7.0 * goal, 3.0 * goal}};
  r.obstacle_signature = obstacle_signature({Point{5.0, 1.0}});
  return r;
}

// Every field, doubles as hex floats: two predictions print the same only when they are
// bit for bit the same.
std::string bits(const Prediction& p) {
  char buffer[1024];
  std::snprintf(buffer, sizeof buffer,
                "mode=%d verdict=%d formula=%d n=%zu min=%zu dl=%a cet=%a pat=%a tat=%a "
                "tafo=%a tafo_formula=%a tmo=%a aux=%a criterion=%d class=%d aux_n=%zu "
                "reduced=%d remaining=%a ret=%a ret_base=%a slack=%a p_miss=%a",
                static_cast<int>(p.mode), static_cast<int>(p.verdict),
                static_cast<int>(p.formula_verdict), p.history_count, p.min_history,
                p.deadline_s, p.cet_s, p.pat_s, p.tat_s, p.tafo_s, p.tafo_formula_s, p.tmo_s,
                p.auxiliary_correction_s, static_cast<int>(p.criterion),
                static_cast<int>(p.auxiliary_class), p.auxiliary_count, p.reduced ? 1 : 0,
                p.remaining_s, p.estimated_return_s, p.estimated_return_base_s, p.slack_s,
                p.miss_probability);
  return buffer;
}

std::string bits(const TaskAcceptedMessage& a) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, "%s mode=%d n=%zu pat=%a tat=%a aux_n=%zu criterion=%d",
                a.task_id.c_str(), static_cast<int>(a.mode), a.history_count, a.pat_s, a.tat_s,
                a.auxiliary_count, static_cast<int>(a.criterion));
  return buffer;
}

std::size_t count_of(const std::vector<std::string>& log, const std::string& call) {
  return static_cast<std::size_t>(std::count(log.begin(), log.end(), call));
}

#ifdef PUNCTUAL_ROUTE_REFRESH_PG
#define ROUTE_REFRESH_TEST(name) TEST(RouteRefreshPg, name)
constexpr int kTasks = 120;
#else
#define ROUTE_REFRESH_TEST(name) TEST(RouteRefresh, name)
constexpr int kTasks = 300;
#endif

// The store of one engine (and its database, with PostgreSQL).
struct Backend {
#ifdef PUNCTUAL_ROUTE_REFRESH_PG
  Backend() : db(std::make_unique<test::TestDatabase>()) {
    PgStoreConfig c;
    c.conninfo = db->conninfo();
    store = std::make_unique<PgHistoryStore>(c);
  }
  std::unique_ptr<test::TestDatabase> db;  // outlives the store
#else
  Backend() : store(std::make_unique<MemoryHistoryStore>()) {}
#endif
  std::unique_ptr<HistoryStore> store;
};

// Skips (or fails, see pg_required()) without a PostgreSQL server.
#ifdef PUNCTUAL_ROUTE_REFRESH_PG
#define NEED_STORE() PUNCTUAL_NEED_PG(shared)
#else
#define NEED_STORE() (void)0
#endif

// One engine over its own store; both engines of a test get the same events.
struct Side {
  Side(bool full_reload, const EngineConfig& config, std::int64_t capacity)
      : inner(*backend.store) {
    inner.put_environment(Environment{"wh-a", "UTC", capacity});
    if (full_reload) {
      store = std::make_unique<FullReloadStore>(inner);
    } else {
      store = std::make_unique<CountingStore>(inner);
    }
    auto logger = std::make_shared<spdlog::logger>(
        "route-refresh", std::make_shared<spdlog::sinks::null_sink_mt>());
    engine = std::make_unique<PredictionEngine>(*store, out, config, logger);
  }

  Backend backend;
  HistoryStore& inner;  ///< the store itself, for the test's own reads
  std::unique_ptr<CountingStore> store;
  RecordingOutputSink out;
  std::unique_ptr<PredictionEngine> engine;
};

EngineConfig test_config() {
  EngineConfig config;
  config.prediction.min_history = 3;
  config.prediction.tmo_per_moving_obstacle_s = 2.0;
  config.environments = {"wh-a"};
  config.summary_min_interval_s = 1e9;
  config.clock_s = [] { return 500.0; };
  AuxiliarySetting aux;
  aux.enabled = true;
  aux.criterion.kind = CriterionKind::LatestN;
  aux.criterion.latest_n = 4;
  config.auxiliary["wh-a"] = aux;
  return config;
}

struct Running {
  std::string id;
  std::string robot;
  RouteKey route;
};

// kTasks tasks, 8 in flight at a time on 6 routes of unequal traffic, in an environment
// whose history holds 12 records: the capacity is reached after a dozen finishes, and from
// then on each finish replaces the environment's oldest record, often of another route.
ROUTE_REFRESH_TEST(PredictionsAreThoseOfAFullReloadAcrossTheCapacityBoundary) {
  NEED_STORE();
  const EngineConfig config = test_config();
  Side incremental(false, config, 12);
  Side reference(true, config, 12);
  std::mt19937_64 rng(20261219);
  std::discrete_distribution<int> pick_route({8, 4, 2, 1, 1, 1});
  std::normal_distribution<double> pt(40.0, 3.0);
  std::normal_distribution<double> rt(60.0, 5.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  std::vector<Running> running;
  double at_s = 1.7e9;
  int started = 0;
  int finished = 0;
  int finished_at_capacity = 0;
  int started_checked = 0;
  while (finished < kTasks) {
    if (running.size() < 8 && started < kTasks) {
      Running r{"t" + std::to_string(started), "robot-" + std::to_string(started),
                route_to(pick_route(rng))};
      ++started;
      at_s += 7.0;
      TaskStarted e;
      e.task_id = r.id;
      e.robot_id = r.robot;
      e.route = r.route;
      e.known_obstacles = {Point{5.0, 1.0}};
      e.deadline_s = 95.0 + 20.0 * unit(rng);
      e.started_at_s = at_s;
      // What the store holds for the route now: what the task must be predicted from.
      const std::optional<RouteStatistics> now =
          incremental.inner.route_statistics(r.route, config.matching);
      incremental.engine->on_task_started(e);
      reference.engine->on_task_started(e);
      {
        std::lock_guard<std::mutex> lock(incremental.out.mutex);
        ASSERT_FALSE(incremental.out.accepted.empty());
        const TaskAcceptedMessage& a = incremental.out.accepted.back();
        ASSERT_EQ(a.task_id, r.id);
        EXPECT_EQ(a.history_count, now ? now->count : 0u) << r.id;
        if (now) {
          EXPECT_EQ(a.pat_s, now->pat_s) << r.id;
          EXPECT_EQ(a.tat_s, now->tat_s) << r.id;
          ++started_checked;
        }
      }
      running.push_back(std::move(r));
      continue;
    }
    // Finish a task in flight, not always the oldest.
    const std::size_t k =
        std::uniform_int_distribution<std::size_t>(0, running.size() - 1)(rng);
    const Running r = running[k];
    running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
    const bool obstacle = unit(rng) < 0.15;
    GoalReached g;
    g.task_id = r.id;
    g.robot_id = r.robot;
    g.cet_s = pt(rng) + (obstacle ? 6.0 : 0.0);
    g.fixed_unknown_outbound = obstacle ? 1 : 0;
    g.mean_velocity_outbound_mps = 0.8;
    TaskFinished f;
    f.task_id = r.id;
    f.robot_id = r.robot;
    f.partial_time_s = g.cet_s;
    f.total_time_s = g.cet_s + rt(rng) + (obstacle ? 4.0 * static_cast<int>(unit(rng) * 3) : 0.0);
    f.fixed_unknown_outbound = g.fixed_unknown_outbound;
    f.fixed_unknown_return = obstacle ? static_cast<int>(unit(rng) * 3) : 0;
    f.mean_velocity_mps = 0.8;
    f.end = EndReason::Completed;
    if (incremental.inner.history_size("wh-a") == 12) ++finished_at_capacity;
    for (Side* side : {&incremental, &reference}) {
      side->engine->on_goal_reached(g);
      side->engine->on_task_finished(f);
    }
    ++finished;
  }

  ASSERT_EQ(incremental.inner.history_size("wh-a"), 12);
  EXPECT_GT(finished_at_capacity, kTasks * 3 / 4);
  EXPECT_GT(started_checked, kTasks * 3 / 4);
  const auto a = incremental.out.predictions_copy();
  const auto b = reference.out.predictions_copy();
  ASSERT_EQ(a.size(), static_cast<std::size_t>(kTasks));
  ASSERT_EQ(a.size(), b.size());
  std::size_t predicted = 0;
  std::size_t with_correction = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].task_id, b[i].task_id);
    EXPECT_EQ(bits(a[i].prediction), bits(b[i].prediction)) << a[i].task_id;
    if (a[i].prediction.mode == Mode::Prediction) ++predicted;
    if (a[i].prediction.auxiliary_correction_s != 0.0) ++with_correction;
  }
  EXPECT_GT(predicted, static_cast<std::size_t>(kTasks / 2));  // quiet routes keep few records: LEARNING
  EXPECT_GT(with_correction, 0u);
  {
    std::lock_guard<std::mutex> la(incremental.out.mutex);
    std::lock_guard<std::mutex> lb(reference.out.mutex);
    ASSERT_EQ(incremental.out.accepted.size(), reference.out.accepted.size());
    for (std::size_t i = 0; i < incremental.out.accepted.size(); ++i) {
      EXPECT_EQ(bits(incremental.out.accepted[i]), bits(reference.out.accepted[i]));
    }
    ASSERT_EQ(incremental.out.outcomes.size(), reference.out.outcomes.size());
    for (std::size_t i = 0; i < incremental.out.outcomes.size(); ++i) {
      EXPECT_EQ(incremental.out.outcomes[i].prediction_correct,
                reference.out.outcomes[i].prediction_correct);
    }
  }
  // The same answers for fewer reads.
  const std::size_t reads = count_of(incremental.store->log(), "route_statistics");
  const std::size_t reads_full = count_of(reference.store->log(), "route_statistics");
  EXPECT_LT(reads, reads_full) << reads << " against " << reads_full;
  std::printf("route_statistics calls: %zu incremental, %zu full reload\n", reads, reads_full);
}

// With 10 routes cached (a task in flight on each) and the history full, a finish calls
// the store once to write and reads again the statistics of the finished task's route and
// of the route whose oldest record it replaced: no history_size, no read of the others.
ROUTE_REFRESH_TEST(AFinishAtCapacityReadsOnlyTheRoutesItChanged) {
  NEED_STORE();
  EngineConfig config = test_config();
  config.auxiliary.clear();
  Side side(false, config, 20);
  double at_s = 1.7e9;
  int n = 0;
  auto start = [&](int goal) {
    TaskStarted e;
    e.task_id = "t" + std::to_string(n);
    e.robot_id = "robot-" + std::to_string(n);
    ++n;
    e.route = route_to(goal);
    e.known_obstacles = {Point{5.0, 1.0}};
    e.deadline_s = 110.0;
    e.started_at_s = (at_s += 10.0);
    side.engine->on_task_started(e);
    return e;
  };
  auto finish = [&](const TaskStarted& e) {
    GoalReached g;
    g.task_id = e.task_id;
    g.robot_id = e.robot_id;
    g.cet_s = 40.0;
    g.mean_velocity_outbound_mps = 0.8;
    side.engine->on_goal_reached(g);
    TaskFinished f;
    f.task_id = e.task_id;
    f.robot_id = e.robot_id;
    f.partial_time_s = 40.0;
    f.total_time_s = 100.0 + n % 7;
    f.mean_velocity_mps = 0.8;
    side.engine->on_task_finished(f);
  };
  // Two records per route, route 0's first: the history is full.
  for (int round = 0; round < 2; ++round) {
    for (int goal = 0; goal < 10; ++goal) finish(start(goal));
  }
  ASSERT_EQ(side.inner.history_size("wh-a"), 20);
  std::vector<TaskStarted> parked;
  for (int goal = 0; goal < 10; ++goal) parked.push_back(start(goal));
  ASSERT_EQ(side.engine->cached_routes(), 10u);

  const TaskStarted last = start(5);
  const std::size_t before = side.store->log().size();
  {
    GoalReached g;
    g.task_id = last.task_id;
    g.robot_id = last.robot_id;
    g.cet_s = 40.0;
    side.engine->on_goal_reached(g);
  }
  const std::size_t at_goal = side.store->log().size();
  TaskFinished f;
  f.task_id = last.task_id;
  f.robot_id = last.robot_id;
  f.partial_time_s = 40.0;
  f.total_time_s = 101.0;
  f.mean_velocity_mps = 0.8;
  side.engine->on_task_finished(f);
  const std::vector<std::string> log = side.store->log();
  const std::vector<std::string> calls(log.begin() + static_cast<std::ptrdiff_t>(at_goal),
                                       log.end());
  ASSERT_GT(at_goal, before);
  std::string listed;
  for (const std::string& c : calls) listed += c + " ";
  EXPECT_EQ(count_of(calls, "finish_task"), 1u) << listed;
  EXPECT_EQ(count_of(calls, "history_size"), 0u) << listed;
  // Route 5 (the record's) and route 0 (its oldest record went).
  EXPECT_EQ(count_of(calls, "route_statistics"), 2u) << listed;
  EXPECT_EQ(calls.size(), 3u) << listed;
  EXPECT_EQ(side.inner.history_size("wh-a"), 20);

  // And the statistics the cache now holds are the store's: route 0 lost a record.
  const TaskStarted probe = start(0);
  std::lock_guard<std::mutex> lock(side.out.mutex);
  EXPECT_EQ(side.out.accepted.back().task_id, probe.task_id);
  EXPECT_EQ(side.out.accepted.back().history_count, 1u);
}

}  // namespace
}  // namespace punctual
