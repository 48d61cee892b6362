// The HistoryStore contract, one suite run against every implementation: compiled into
// punctual_store_tests for MemoryHistoryStore and, with PUNCTUAL_STORE_CONTRACT_PG, into
// punctual_store_pg_tests for PgHistoryStore.

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/core/Plausibility.hpp>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Statistics.hpp>
#include <punctual/store/HistoryStore.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>
#include <punctual/store/WriteBehindStore.hpp>

#include "StoreTestData.hpp"

#ifdef PUNCTUAL_STORE_CONTRACT_PG
#include "PgTestSupport.hpp"
#endif

namespace punctual::test {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct MemoryFactory {
  static bool available(std::string*) { return true; }
  static std::unique_ptr<HistoryStore> make() { return std::make_unique<MemoryHistoryStore>(); }
};

// The write-behind store over `Inner`: the contract holds for what it answers from its copy
// in memory, and for the durable store behind it once everything is written.
template <typename Inner>
struct WriteBehindFactory {
  static bool available(std::string* why) { return Inner::available(why); }
  static std::unique_ptr<HistoryStore> make() {
    WriteBehindConfig c;
    c.journal_dir = scratch_dir("write-behind-contract");
    return std::make_unique<WriteBehindStore>(Inner::make(), MatchingRule{}, c);
  }
};

template <typename Factory>
class StoreContract : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!Factory::available(&why)) {
#ifdef PUNCTUAL_STORE_CONTRACT_PG
      if (pg_required()) FAIL() << why;
#endif
      GTEST_SKIP() << why;
    }
    store_ = Factory::make();
  }

  HistoryStore& store() { return *store_; }

  std::unique_ptr<HistoryStore> store_;
  MatchingRule rule_{};  // tolerance 0.25 m
};

TYPED_TEST_SUITE_P(StoreContract);

// A route used by most tests: unnamed stations in environment "w".
RouteKey base_route() { return route("w", at(0.0, 0.0), at(10.0, 0.0)); }

void expect_statistics_near(const RouteStatistics& a, const RouteStatistics& b) {
  EXPECT_EQ(a.count, b.count);
  EXPECT_NEAR(a.pat_s, b.pat_s, 1e-9);
  EXPECT_NEAR(a.tat_s, b.tat_s, 1e-9);
  EXPECT_NEAR(a.pt_stddev_s, b.pt_stddev_s, 1e-9);
  EXPECT_NEAR(a.tt_stddev_s, b.tt_stddev_s, 1e-9);
  EXPECT_NEAR(a.rt_stddev_s, b.rt_stddev_s, 1e-9);
  EXPECT_NEAR(a.pt_rt_covariance_s2, b.pt_rt_covariance_s2, 1e-9);
  EXPECT_NEAR(a.pt_min_s, b.pt_min_s, 1e-9);
  EXPECT_NEAR(a.pt_max_s, b.pt_max_s, 1e-9);
  EXPECT_NEAR(a.tt_min_s, b.tt_min_s, 1e-9);
  EXPECT_NEAR(a.tt_max_s, b.tt_max_s, 1e-9);
  EXPECT_NEAR(a.mean_velocity_mps, b.mean_velocity_mps, 1e-9);
}

Prediction sample_prediction(Mode mode) {
  Prediction p;
  p.mode = mode;
  p.verdict = mode == Mode::Prediction ? Verdict::Miss : Verdict::Unknown;
  p.history_count = 12;
  p.min_history = 10;
  p.deadline_s = 120.0;
  p.cet_s = 61.3;
  p.pat_s = 50.1;
  p.tat_s = 105.7;
  p.tafo_s = 11.2 + 8.0666666666666664;
  p.tafo_formula_s = 11.2;
  p.tmo_s = 2.0;
  p.auxiliary_correction_s = 8.0666666666666664;
  p.criterion = CriterionKind::LatestN;
  p.auxiliary_class = MajorityClass::More;
  p.auxiliary_count = 4;
  p.reduced = false;
  p.remaining_s = 58.7;
  p.estimated_return_s = 76.86666666666666;
  p.estimated_return_base_s = 68.8;
  p.slack_s = -18.16666666666666;
  return p;
}

void expect_prediction_eq(const Prediction& a, const Prediction& b) {
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.verdict, b.verdict);
  EXPECT_EQ(a.history_count, b.history_count);
  EXPECT_EQ(a.min_history, b.min_history);
  EXPECT_EQ(a.deadline_s, b.deadline_s);
  EXPECT_EQ(a.cet_s, b.cet_s);
  EXPECT_EQ(a.pat_s, b.pat_s);
  EXPECT_EQ(a.tat_s, b.tat_s);
  EXPECT_EQ(a.tafo_s, b.tafo_s);
  EXPECT_EQ(a.tafo_formula_s, b.tafo_formula_s);
  EXPECT_EQ(a.tmo_s, b.tmo_s);
  EXPECT_EQ(a.auxiliary_correction_s, b.auxiliary_correction_s);
  EXPECT_EQ(a.criterion, b.criterion);
  EXPECT_EQ(a.auxiliary_class, b.auxiliary_class);
  EXPECT_EQ(a.auxiliary_count, b.auxiliary_count);
  EXPECT_EQ(a.reduced, b.reduced);
  EXPECT_EQ(a.remaining_s, b.remaining_s);
  EXPECT_EQ(a.estimated_return_s, b.estimated_return_s);
  EXPECT_EQ(a.estimated_return_base_s, b.estimated_return_base_s);
  EXPECT_EQ(a.slack_s, b.slack_s);
}

GoalReached goal_of(const std::string& task_id) {
  GoalReached g;
  g.task_id = task_id;
  g.robot_id = "robot-1";
  g.cet_s = 61.3;
  g.fixed_unknown_outbound = 1;
  g.moving_unknown_outbound = 2;
  g.fixed_avoidance_outbound_s = 7.5;
  g.moving_avoidance_outbound_s = 3.25;
  g.mean_velocity_outbound_mps = 0.75;
  return g;
}

// ---------------------------------------------------------------- environments

TYPED_TEST_P(StoreContract, UnknownEnvironmentIsMadeOnFirstUseWithDefaults) {
  EXPECT_FALSE(this->store().environment("w").has_value());
  EXPECT_EQ(this->store().history_size("w"), 0);
  ASSERT_TRUE(this->store().add_history(history("t1", base_route(), 50, 100, 1e9), this->rule_));
  const auto env = this->store().environment("w");
  ASSERT_TRUE(env.has_value());
  EXPECT_EQ(env->id, "w");
  EXPECT_EQ(env->time_zone, "UTC");
  EXPECT_EQ(env->history_capacity, 1000);
  EXPECT_EQ(this->store().history_size("w"), 1);
}

TYPED_TEST_P(StoreContract, PutEnvironmentCreatesAndUpdates) {
  this->store().put_environment(Environment{"w", "America/Sao_Paulo", 50});
  auto env = this->store().environment("w");
  ASSERT_TRUE(env.has_value());
  EXPECT_EQ(env->time_zone, "America/Sao_Paulo");
  EXPECT_EQ(env->history_capacity, 50);
  this->store().put_environment(Environment{"w", "Europe/Berlin", 7});
  env = this->store().environment("w");
  ASSERT_TRUE(env.has_value());
  EXPECT_EQ(env->time_zone, "Europe/Berlin");
  EXPECT_EQ(env->history_capacity, 7);
}

// ---------------------------------------------------------------- statistics

TYPED_TEST_P(StoreContract, StatisticsAgreeWithCore) {
  EXPECT_FALSE(this->store().route_statistics(base_route(), this->rule_).has_value());

  std::mt19937 gen(42);
  std::uniform_real_distribution<double> pt(40.0, 60.0), back(50.0, 70.0), vel(0.5, 1.5);
  std::vector<HistoryRecord> records;
  for (int i = 0; i < 60; ++i) {
    const double p = pt(gen);
    records.push_back(history("t" + std::to_string(i), base_route(), p, p + back(gen),
                              1.6e9 + i * 60.0, vel(gen)));
    ASSERT_TRUE(this->store().add_history(records.back(), this->rule_));
  }
  // Another route's records do not count.
  ASSERT_TRUE(this->store().add_history(
      history("other", route("w", at(0, 0), at(30, 0)), 1, 2, 1.6e9), this->rule_));

  const auto stats = this->store().route_statistics(base_route(), this->rule_);
  const auto expected = compute_statistics(records);
  ASSERT_TRUE(stats.has_value());
  ASSERT_TRUE(expected.has_value());
  expect_statistics_near(*stats, *expected);
}

TYPED_TEST_P(StoreContract, StatisticsOfOneRecordHaveZeroDeviation) {
  ASSERT_TRUE(this->store().add_history(history("t1", base_route(), 47.1, 105.6, 1e9, 0.256),
                                        this->rule_));
  const auto stats = this->store().route_statistics(base_route(), this->rule_);
  ASSERT_TRUE(stats.has_value());
  EXPECT_EQ(stats->count, 1u);
  EXPECT_DOUBLE_EQ(stats->pat_s, 47.1);
  EXPECT_DOUBLE_EQ(stats->tat_s, 105.6);
  EXPECT_EQ(stats->pt_stddev_s, 0.0);
  EXPECT_EQ(stats->tt_stddev_s, 0.0);
  EXPECT_DOUBLE_EQ(stats->pt_min_s, 47.1);
  EXPECT_DOUBLE_EQ(stats->tt_max_s, 105.6);
  EXPECT_DOUBLE_EQ(stats->mean_velocity_mps, 0.256);
}

// ---------------------------------------------------------------- matching

TYPED_TEST_P(StoreContract, NamedStationsMatchByNameOnly) {
  const RouteKey stored = route("w", named("dock", 0, 0), named("shelf-7", 10, 0));
  ASSERT_TRUE(this->store().add_history(history("t1", stored, 50, 100, 1e9), this->rule_));

  // Same names, re-surveyed far away: still the route.
  const RouteKey moved = route("w", named("dock", 3, 4), named("shelf-7", 40, 40));
  EXPECT_EQ(ids(this->store().route_records(moved, this->rule_)),
            std::vector<std::string>{"t1"});
  // A different name at the very same coordinates is another route.
  const RouteKey other = route("w", named("dock-2", 0, 0), named("shelf-7", 10, 0));
  EXPECT_FALSE(this->store().route_statistics(other, this->rule_).has_value());
  // A query without names matches by distance, whatever the stored names.
  EXPECT_EQ(this->store().route_statistics(route("w", at(0.1, 0), at(10, 0.1)), this->rule_)
                ->count,
            1u);
  EXPECT_FALSE(
      this->store().route_statistics(route("w", at(1, 0), at(10, 0)), this->rule_).has_value());
}

TYPED_TEST_P(StoreContract, NameOnlyStationsNeverMatchByCoordinates) {
  HistoryStore& s = this->store();
  // A coordinates-only record at the map origin.
  const RouteKey origin = route("w", at(0, 0), at(10, 0));
  ASSERT_TRUE(s.add_history(history("at-origin", origin, 50, 100, 1e9), this->rule_));
  // A name-only home is not the origin: no match, whatever the tolerance.
  const RouteKey by_name = route("w", station_by_name("dock"), at(10, 0));
  EXPECT_FALSE(s.route_statistics(by_name, this->rule_).has_value());
  EXPECT_FALSE(s.route_statistics(by_name, MatchingRule{1000.0}).has_value());
  // Its record makes a route of its own, found by name only.
  ASSERT_TRUE(s.add_history(history("by-name", by_name, 52, 104, 1e9 + 1), this->rule_));
  EXPECT_EQ(ids(s.route_records(origin, this->rule_)), std::vector<std::string>{"at-origin"});
  EXPECT_EQ(ids(s.route_records(route("w", at(0.05, 0), at(10, 0)), MatchingRule{1000.0})),
            std::vector<std::string>{"at-origin"});
  const auto named_records = s.route_records(by_name, this->rule_);
  ASSERT_EQ(ids(named_records), std::vector<std::string>{"by-name"});
  EXPECT_FALSE(named_records[0].route.home.has_position);
  EXPECT_EQ(named_records[0].route.home.name, "dock");
  EXPECT_TRUE(named_records[0].route.goal.has_position);
  // The same name with coordinates elsewhere matches it by name (and, with coordinates at
  // the origin, the unnamed origin record by distance as well).
  EXPECT_EQ(ids(s.route_records(route("w", named("dock", 5, 5), at(10, 0)), this->rule_)),
            std::vector<std::string>{"by-name"});
  EXPECT_EQ(ids(s.route_records(route("w", named("dock", 0, 0), at(10, 0)), this->rule_)),
            (std::vector<std::string>{"at-origin", "by-name"}));
  // A name on one side only and coordinates on both: the distance decides.
  EXPECT_EQ(ids(s.route_records(route("w", named("gate", 0.1, 0), at(10, 0)), this->rule_)),
            std::vector<std::string>{"at-origin"});

  // The auxiliary history follows the same rule.
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  ASSERT_TRUE(s.add_auxiliary(auxiliary("aux-origin", "w", at(0, 0), at(10, 0), 1e9, 1, 2.0),
                              this->rule_));
  EXPECT_TRUE(s.auxiliary_records(by_name, this->rule_, all).empty());
  ASSERT_TRUE(s.add_auxiliary(
      auxiliary("aux-name", "w", station_by_name("dock"), at(10, 0), 1e9 + 1, 1, 3.0),
      this->rule_));
  const auto aux = s.auxiliary_records(by_name, this->rule_, all);
  ASSERT_EQ(ids(aux), std::vector<std::string>{"aux-name"});
  EXPECT_FALSE(aux[0].home.has_position);
  EXPECT_EQ(ids(s.auxiliary_records(origin, this->rule_, all)),
            std::vector<std::string>{"aux-origin"});

  // A task keeps its name-only station.
  ASSERT_TRUE(s.start_task(started("task-name", by_name, 1e9)));
  const auto row = s.task("task-name");
  ASSERT_TRUE(row.has_value());
  EXPECT_FALSE(row->started.route.home.has_position);
  EXPECT_EQ(row->started.route.home.name, "dock");
  EXPECT_TRUE(row->started.route.goal.has_position);
  EXPECT_EQ(row->started.route.goal.position.x_m, 10.0);
  // A station with neither name nor coordinates is refused.
  Station nothing;
  nothing.has_position = false;
  EXPECT_THROW(s.route_statistics(route("w", nothing, at(10, 0)), this->rule_),
               std::invalid_argument);
}

TYPED_TEST_P(StoreContract, UnnamedStationsMatchWithinTolerance) {
  ASSERT_TRUE(this->store().add_history(history("t1", route("w", at(1, 1), at(5, 5)), 50, 100, 1e9),
                                        this->rule_));
  // 0.2 m off: inside 0.25 m. 0.3 m off: outside, unless the tolerance is widened.
  EXPECT_TRUE(this->store()
                  .route_statistics(route("w", at(1.2, 1), at(5, 5)), this->rule_)
                  .has_value());
  EXPECT_TRUE(this->store()
                  .route_statistics(route("w", at(1, 1), at(5.12, 5.16)), this->rule_)
                  .has_value());  // 0.2 m diagonally
  EXPECT_FALSE(this->store()
                   .route_statistics(route("w", at(1.3, 1), at(5, 5)), this->rule_)
                   .has_value());
  EXPECT_TRUE(this->store()
                  .route_statistics(route("w", at(1.3, 1), at(5, 5)), MatchingRule{0.5})
                  .has_value());
  // Environment and signature must be equal.
  EXPECT_FALSE(this->store()
                   .route_statistics(route("x", at(1, 1), at(5, 5)), this->rule_)
                   .has_value());
  EXPECT_FALSE(this->store()
                   .route_statistics(route("w", at(1, 1), at(5, 5), "sig-b"), this->rule_)
                   .has_value());
}

TYPED_TEST_P(StoreContract, RecordJoinsTheFirstMatchingRoute) {
  ASSERT_TRUE(this->store().add_history(history("t1", route("w", at(0, 0), at(10, 0)), 50, 100, 1e9),
                                        this->rule_));
  // Within tolerance of the first route: joins it and is reported with its stations.
  ASSERT_TRUE(this->store().add_history(
      history("t2", route("w", at(0.2, 0), at(10, 0)), 52, 104, 1e9 + 10), this->rule_));
  // 0.4 m from the first route: a route of its own.
  ASSERT_TRUE(this->store().add_history(
      history("t3", route("w", at(0.4, 0), at(10, 0)), 54, 108, 1e9 + 20), this->rule_));

  const auto first = this->store().route_records(route("w", at(0, 0), at(10, 0)), this->rule_);
  ASSERT_EQ(ids(first), (std::vector<std::string>{"t1", "t2"}));
  EXPECT_EQ(first[1].route.home.position.x_m, 0.0);
  // A query between the two routes matches both, records in insertion order.
  EXPECT_EQ(ids(this->store().route_records(route("w", at(0.2, 0), at(10, 0)), this->rule_)),
            (std::vector<std::string>{"t1", "t2", "t3"}));
  EXPECT_EQ(ids(this->store().route_records(route("w", at(0.45, 0), at(10, 0)), this->rule_)),
            (std::vector<std::string>{"t3"}));
}

TYPED_TEST_P(StoreContract, RecordsComeBackAsStoredOldestFirst) {
  HistoryRecord a = history("t-a", base_route(), 47.125, 105.5, 1394485440.123456, 0.256);
  a.known_obstacle_count = 3;
  a.known_obstacles = {Point{873.0, 232.0}, Point{-0.1, 1e-7}, Point{12.5, -3.75}};
  HistoryRecord b = history("t-b", base_route(), 46.8, 106.2, 1394485000.0, 0.253);
  b.known_obstacles = {};
  b.known_obstacle_count = 0;
  ASSERT_TRUE(this->store().add_history(a, this->rule_));
  ASSERT_TRUE(this->store().add_history(b, this->rule_));

  const auto records = this->store().route_records(base_route(), this->rule_);
  ASSERT_EQ(records.size(), 2u);
  // Insertion order, not start time.
  EXPECT_EQ(records[0].task_id, "t-a");
  EXPECT_EQ(records[1].task_id, "t-b");
  const HistoryRecord& r = records[0];
  EXPECT_EQ(r.route.environment, "w");
  EXPECT_EQ(r.route.obstacle_signature, "sig-a");
  EXPECT_EQ(r.route.goal.position.x_m, 10.0);
  EXPECT_EQ(r.partial_time_s, 47.125);
  EXPECT_EQ(r.total_time_s, 105.5);
  EXPECT_EQ(r.known_obstacle_count, 3);
  EXPECT_EQ(r.mean_velocity_mps, 0.256);
  ASSERT_EQ(r.known_obstacles.size(), 3u);
  EXPECT_EQ(r.known_obstacles[1].x_m, -0.1);
  EXPECT_EQ(r.known_obstacles[1].y_m, 1e-7);
  EXPECT_EQ(r.known_obstacles[2].y_m, -3.75);
  EXPECT_NEAR(r.started_at_s, 1394485440.123456, 1e-6);
  EXPECT_TRUE(records[1].known_obstacles.empty());
}

// ---------------------------------------------------------------- capacity

TYPED_TEST_P(StoreContract, EnvironmentCapacityReplacesItsOldestRecord) {
  this->store().put_environment(Environment{"w", "UTC", 3});
  const RouteKey a = base_route();
  const RouteKey b = route("w", at(0, 0), at(20, 0));
  ASSERT_TRUE(this->store().add_history(history("a1", a, 50, 100, 1e9), this->rule_));
  ASSERT_TRUE(this->store().add_history(history("b1", b, 50, 100, 1e9), this->rule_));
  ASSERT_TRUE(this->store().add_history(history("a2", a, 51, 101, 1e9), this->rule_));
  EXPECT_EQ(this->store().history_size("w"), 3);
  ASSERT_TRUE(this->store().add_history(history("b2", b, 52, 102, 1e9), this->rule_));
  ASSERT_TRUE(this->store().add_history(history("a3", a, 53, 103, 1e9), this->rule_));
  EXPECT_EQ(this->store().history_size("w"), 3);
  // a1 then b1 were the oldest of the environment.
  EXPECT_EQ(ids(this->store().route_records(a, this->rule_)),
            (std::vector<std::string>{"a2", "a3"}));
  EXPECT_EQ(ids(this->store().route_records(b, this->rule_)), std::vector<std::string>{"b2"});
  EXPECT_EQ(this->store().route_statistics(a, this->rule_)->count, 2u);
  // Other environments are untouched by this one's capacity.
  ASSERT_TRUE(this->store().add_history(history("x1", route("x", at(0, 0), at(1, 1)), 5, 9, 1e9),
                                        this->rule_));
  EXPECT_EQ(this->store().history_size("w"), 3);
  EXPECT_EQ(this->store().history_size("x"), 1);
}

TYPED_TEST_P(StoreContract, RoutesListEachRouteOfTheEnvironmentWithItsRecordCount) {
  HistoryStore& s = this->store();
  EXPECT_TRUE(s.routes("w").empty());
  const RouteKey a = base_route();
  const RouteKey b = route("w", station_by_name("dock"), named("shelf-9", 4.0, 2.0));
  ASSERT_TRUE(s.add_history(history("a1", a, 50, 100, 1e9), this->rule_));
  ASSERT_TRUE(s.add_history(history("b1", b, 30, 70, 1e9), this->rule_));
  ASSERT_TRUE(s.add_history(history("a2", a, 51, 101, 1e9), this->rule_));
  ASSERT_TRUE(s.add_history(history("x1", route("x", at(0, 0), at(1, 1)), 5, 9, 1e9), this->rule_));
  const std::vector<RouteSummary> listed = s.routes("w");
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[0].records, 2);
  EXPECT_TRUE(route_matches(a, listed[0].route, this->rule_));
  EXPECT_EQ(listed[1].records, 1);
  EXPECT_EQ(listed[1].route.home.name, "dock");
  EXPECT_FALSE(listed[1].route.home.has_position);
  EXPECT_EQ(listed[1].route.goal.name, "shelf-9");
  EXPECT_DOUBLE_EQ(listed[1].route.goal.position.x_m, 4.0);
  EXPECT_EQ(s.routes("x").size(), 1u);
  EXPECT_THROW(s.routes(""), std::invalid_argument);
}

// A busy route and a quiet one in an environment of capacity 3.
template <typename Store>
void fill_busy_and_quiet(Store& s, const MatchingRule& rule) {
  const RouteKey busy = base_route();
  const RouteKey quiet = route("w", at(0, 0), at(20, 0));
  ASSERT_TRUE(s.add_history(history("quiet-1", quiet, 50, 100, 1e9), rule));
  ASSERT_TRUE(s.add_history(history("quiet-2", quiet, 51, 101, 1e9 + 1), rule));
  for (int i = 1; i <= 5; ++i) {
    ASSERT_TRUE(s.add_history(
        history("busy-" + std::to_string(i), busy, 50 + i, 100 + i, 1e9 + 10 + i), rule));
  }
}

TYPED_TEST_P(StoreContract, EnvironmentScopeLetsABusyRouteEvictAQuietOne) {
  HistoryStore& s = this->store();
  s.put_environment(Environment{"w", "UTC", 3});  // the scope defaults to the environment
  EXPECT_EQ(s.environment("w")->history_capacity_scope, HistoryCapacityScope::Environment);
  fill_busy_and_quiet(s, this->rule_);
  EXPECT_EQ(s.history_size("w"), 3);
  EXPECT_EQ(ids(s.route_records(base_route(), this->rule_)),
            (std::vector<std::string>{"busy-3", "busy-4", "busy-5"}));
  EXPECT_FALSE(s.route_statistics(route("w", at(0, 0), at(20, 0)), this->rule_).has_value());
}

TYPED_TEST_P(StoreContract, RouteScopeKeepsEachRoutesOwnRecords) {
  HistoryStore& s = this->store();
  Environment env{"w", "UTC", 3};
  env.history_capacity_scope = HistoryCapacityScope::Route;
  s.put_environment(env);
  const auto kept = s.environment("w");
  ASSERT_TRUE(kept.has_value());
  EXPECT_EQ(kept->history_capacity_scope, HistoryCapacityScope::Route);
  EXPECT_EQ(kept->history_capacity, 3);
  fill_busy_and_quiet(s, this->rule_);
  const RouteKey quiet = route("w", at(0, 0), at(20, 0));
  // The busy route evicted only its own oldest records; the quiet one keeps both.
  EXPECT_EQ(ids(s.route_records(base_route(), this->rule_)),
            (std::vector<std::string>{"busy-3", "busy-4", "busy-5"}));
  EXPECT_EQ(ids(s.route_records(quiet, this->rule_)),
            (std::vector<std::string>{"quiet-1", "quiet-2"}));
  EXPECT_EQ(s.history_size("w"), 5);
  // A route capacity below the environment's still applies to its route.
  s.set_route_capacity(quiet, this->rule_, 1);
  EXPECT_EQ(ids(s.route_records(quiet, this->rule_)), std::vector<std::string>{"quiet-2"});
  EXPECT_EQ(s.history_size("w"), 4);
  s.set_route_capacity(quiet, this->rule_, std::nullopt);
  // Lowering the capacity trims every route at once.
  env.history_capacity = 2;
  s.put_environment(env);
  EXPECT_EQ(ids(s.route_records(base_route(), this->rule_)),
            (std::vector<std::string>{"busy-4", "busy-5"}));
  EXPECT_EQ(ids(s.route_records(quiet, this->rule_)), std::vector<std::string>{"quiet-2"});
  EXPECT_EQ(s.history_size("w"), 3);
  // Back to the environment scope: the environment's oldest go, whatever their route.
  env.history_capacity_scope = HistoryCapacityScope::Environment;
  s.put_environment(env);
  EXPECT_EQ(s.history_size("w"), 2);
  EXPECT_EQ(ids(s.route_records(base_route(), this->rule_)),
            (std::vector<std::string>{"busy-4", "busy-5"}));
  EXPECT_FALSE(s.route_statistics(quiet, this->rule_).has_value());
}

TYPED_TEST_P(StoreContract, RouteCapacityReplacesTheRoutesOldestRecord) {
  const RouteKey a = base_route();
  const RouteKey b = route("w", at(0, 0), at(20, 0));
  this->store().set_route_capacity(a, this->rule_, 2);
  ASSERT_TRUE(this->store().add_history(history("a1", a, 50, 100, 1e9), this->rule_));
  ASSERT_TRUE(this->store().add_history(history("b1", b, 50, 100, 1e9), this->rule_));
  ASSERT_TRUE(this->store().add_history(history("a2", a, 51, 101, 1e9), this->rule_));
  ASSERT_TRUE(this->store().add_history(history("a3", a, 52, 102, 1e9), this->rule_));
  EXPECT_EQ(ids(this->store().route_records(a, this->rule_)),
            (std::vector<std::string>{"a2", "a3"}));
  EXPECT_EQ(ids(this->store().route_records(b, this->rule_)), std::vector<std::string>{"b1"});
  EXPECT_EQ(this->store().history_size("w"), 3);
}

TYPED_TEST_P(StoreContract, LoweringACapacityTrimsAtOnce) {
  const RouteKey a = base_route();
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(this->store().add_history(
        history("a" + std::to_string(i), a, 50 + i, 100 + i, 1e9 + i), this->rule_));
  }
  this->store().set_route_capacity(a, this->rule_, 3);
  EXPECT_EQ(ids(this->store().route_records(a, this->rule_)),
            (std::vector<std::string>{"a2", "a3", "a4"}));
  EXPECT_EQ(this->store().history_size("w"), 3);
  this->store().put_environment(Environment{"w", "UTC", 2});
  EXPECT_EQ(ids(this->store().route_records(a, this->rule_)),
            (std::vector<std::string>{"a3", "a4"}));
  EXPECT_EQ(this->store().history_size("w"), 2);
  // Removing the route's capacity leaves the environment's.
  this->store().set_route_capacity(a, this->rule_, std::nullopt);
  this->store().put_environment(Environment{"w", "UTC", 10});
  for (int i = 5; i < 9; ++i) {
    ASSERT_TRUE(this->store().add_history(
        history("a" + std::to_string(i), a, 50 + i, 100 + i, 1e9 + i), this->rule_));
  }
  EXPECT_EQ(this->store().history_size("w"), 6);
}

TYPED_TEST_P(StoreContract, AddHistoryIsIdempotentByTaskId) {
  ASSERT_TRUE(this->store().add_history(history("t1", base_route(), 50, 100, 1e9), this->rule_));
  EXPECT_FALSE(this->store().add_history(history("t1", base_route(), 70, 140, 2e9), this->rule_));
  // Even on another route: the task id is what is unique.
  EXPECT_FALSE(this->store().add_history(
      history("t1", route("w", at(5, 5), at(6, 6)), 1, 2, 1e9), this->rule_));
  const auto records = this->store().route_records(base_route(), this->rule_);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].partial_time_s, 50.0);
  EXPECT_EQ(this->store().history_size("w"), 1);
  EXPECT_TRUE(this->store().route_records(route("w", at(5, 5), at(6, 6)), this->rule_).empty());
}

// ---------------------------------------------------------------- auxiliary history

// Paper Table II, environment "lab", coordinates used as given (in metres), year 2014
// (10 March 2014 was a Monday), times in UTC.
void add_table_two(HistoryStore& store, const MatchingRule& rule) {
  const Station a = at(425, -8778), b = at(6255, 766), c = at(-234, 678), d = at(-444, 234);
  const std::vector<AuxiliaryRecord> rows = {
      auxiliary("ii-1", "lab", a, b, epoch_utc(2014, 3, 10, 21, 4), +1, 7.2),
      auxiliary("ii-2", "lab", c, b, epoch_utc(2014, 3, 10, 19, 23), -1, -9.3),
      auxiliary("ii-3", "lab", a, b, epoch_utc(2014, 3, 10, 22, 4), 0, 0.3),
      auxiliary("ii-4", "lab", a, b, epoch_utc(2014, 3, 10, 22, 14), +1, 8.6),
      auxiliary("ii-5", "lab", c, d, epoch_utc(2014, 3, 11, 9, 2), 0, -0.4),
      auxiliary("ii-6", "lab", a, b, epoch_utc(2014, 3, 11, 12, 15), +1, 8.4),
      auxiliary("ii-7", "lab", a, d, epoch_utc(2014, 3, 12, 23, 4), +2, 15.3),
  };
  for (const AuxiliaryRecord& r : rows) ASSERT_TRUE(store.add_auxiliary(r, rule));
}

TYPED_TEST_P(StoreContract, AuxiliaryLatestNIsThePapersTableTwoExample) {
  add_table_two(this->store(), this->rule_);
  AuxiliaryCriterion latest;
  latest.kind = CriterionKind::LatestN;
  latest.latest_n = 4;
  // The signature of the query does not matter to the auxiliary history.
  const RouteKey query = route("lab", at(425, -8778), at(6255, 766), "any-signature");
  const auto found = this->store().auxiliary_records(query, this->rule_, latest);
  ASSERT_EQ(ids(found), (std::vector<std::string>{"ii-6", "ii-4", "ii-3", "ii-1"}));
  EXPECT_EQ(found[0].dif_obstacles, 1);
  EXPECT_EQ(found[0].dif_time_s, 8.4);
  EXPECT_EQ(found[2].dif_obstacles, 0);
  EXPECT_EQ(found[0].home.position.x_m, 425.0);
  EXPECT_EQ(found[0].goal.position.y_m, 766.0);
  EXPECT_NEAR(found[0].started_at_s, epoch_utc(2014, 3, 11, 12, 15), 1e-6);

  // The paper's conclusion: 3 of the latest 4 found one more obstacle; TAFO += 8.06 s.
  const AuxiliaryCorrection correction = apply_majority_rule(found);
  EXPECT_EQ(correction.winner, MajorityClass::More);
  EXPECT_EQ(correction.winning, 3u);
  EXPECT_NEAR(correction.correction_s, (7.2 + 8.6 + 8.4) / 3.0, 1e-12);

  latest.latest_n = 1;
  EXPECT_EQ(ids(this->store().auxiliary_records(query, this->rule_, latest)),
            std::vector<std::string>{"ii-6"});
  latest.latest_n = 50;
  EXPECT_EQ(this->store().auxiliary_records(query, this->rule_, latest).size(), 4u);
}

TYPED_TEST_P(StoreContract, AuxiliaryAllAndNone) {
  add_table_two(this->store(), this->rule_);
  const RouteKey query = route("lab", at(425, -8778), at(6255, 766));
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  EXPECT_EQ(ids(this->store().auxiliary_records(query, this->rule_, all)),
            (std::vector<std::string>{"ii-6", "ii-4", "ii-3", "ii-1"}));
  EXPECT_EQ(ids(this->store().auxiliary_records(route("lab", at(-234, 678), at(-444, 234)),
                                                this->rule_, all)),
            std::vector<std::string>{"ii-5"});
  EXPECT_TRUE(this->store()
                  .auxiliary_records(route("other", at(425, -8778), at(6255, 766)), this->rule_,
                                     all)
                  .empty());
  EXPECT_TRUE(this->store().auxiliary_records(query, this->rule_, AuxiliaryCriterion{}).empty());
}

TYPED_TEST_P(StoreContract, AuxiliaryTiesAreBrokenByTaskId) {
  const RouteKey query = base_route();
  const double t = epoch_utc(2023, 5, 1, 8, 0);
  for (const char* id : {"k-2", "k-3", "k-1"}) {
    ASSERT_TRUE(this->store().add_auxiliary(
        auxiliary(id, "w", query.home, query.goal, t, 1, 2.0), this->rule_));
  }
  ASSERT_TRUE(this->store().add_auxiliary(
      auxiliary("k-0", "w", query.home, query.goal, t - 1, 1, 2.0), this->rule_));
  AuxiliaryCriterion latest;
  latest.kind = CriterionKind::LatestN;
  latest.latest_n = 2;
  EXPECT_EQ(ids(this->store().auxiliary_records(query, this->rule_, latest)),
            (std::vector<std::string>{"k-1", "k-2"}));
}

// The same UTC instants in an environment on UTC and one on America/Sao_Paulo (UTC-3, no
// daylight saving since 2019). Local times in Sao Paulo are given beside each.
void add_zone_records(HistoryStore& store, const MatchingRule& rule, const std::string& env) {
  const RouteKey q = base_route();
  const std::vector<std::pair<const char*, double>> instants = {
      {"a", epoch_utc(2023, 6, 5, 1, 30)},   // Mon 01:30 UTC; SP Sun 4 Jun 22:30
      {"b", epoch_utc(2023, 6, 5, 12, 0)},   // Mon 12:00 UTC; SP Mon 09:00
      {"c", epoch_utc(2023, 6, 6, 4, 30)},   // Tue 04:30 UTC; SP Tue 01:30
      {"d", epoch_utc(2023, 7, 3, 23, 30)},  // Mon 23:30 UTC; SP Mon 20:30
      {"e", epoch_utc(2023, 6, 10, 2, 0)},   // Sat 02:00 UTC; SP Fri 9 Jun 23:00
      {"f", epoch_utc(2023, 8, 1, 1, 0)},    // Tue 1 Aug 01:00 UTC; SP Mon 31 Jul 22:00
  };
  for (const auto& [id, t] : instants) {
    ASSERT_TRUE(store.add_auxiliary(auxiliary(env + "-" + id, env, q.home, q.goal, t, 1, 1.0),
                                    rule));
  }
}

std::vector<std::string> window_ids(HistoryStore& store, const MatchingRule& rule,
                                    const std::string& env, TimeWindow window) {
  AuxiliaryCriterion c;
  c.kind = CriterionKind::TimeWindow;
  c.window = window;
  RouteKey q = base_route();
  q.environment = env;
  std::vector<std::string> out;
  for (const AuxiliaryRecord& r : store.auxiliary_records(q, rule, c)) {
    out.push_back(r.task_id.substr(r.task_id.find('-') + 1));
  }
  return out;
}

TYPED_TEST_P(StoreContract, AuxiliaryTimeWindowIsLocalToTheEnvironment) {
  this->store().put_environment(Environment{"utc", "UTC", 1000});
  this->store().put_environment(Environment{"sp", "America/Sao_Paulo", 1000});
  add_zone_records(this->store(), this->rule_, "utc");
  add_zone_records(this->store(), this->rule_, "sp");
  using V = std::vector<std::string>;
  HistoryStore& s = this->store();
  const MatchingRule& r = this->rule_;

  // 22:00-02:00 wraps midnight; the end is exclusive (e at 02:00 UTC is out in UTC).
  const TimeWindow night{22 * 60, 2 * 60, 0, 0};
  EXPECT_EQ(window_ids(s, r, "utc", night), (V{"f", "d", "a"}));
  EXPECT_EQ(window_ids(s, r, "sp", night), (V{"f", "e", "c", "a"}));

  // Weekday mask, evaluated on the local date: Monday only, then Sunday only.
  const std::uint8_t monday = 1U << 0, sunday = 1U << 6;
  EXPECT_EQ(window_ids(s, r, "utc", TimeWindow{22 * 60, 2 * 60, monday, 0}), (V{"d", "a"}));
  EXPECT_EQ(window_ids(s, r, "sp", TimeWindow{22 * 60, 2 * 60, monday, 0}), (V{"f"}));
  EXPECT_EQ(window_ids(s, r, "sp", TimeWindow{22 * 60, 2 * 60, sunday, 0}), (V{"a"}));

  // Month mask on the local date: July only. f is August in UTC, July in Sao Paulo.
  const std::uint16_t july = 1U << 6, june = 1U << 5;
  const TimeWindow whole_day_july{600, 600, 0, july};  // start == end: the whole day
  EXPECT_EQ(window_ids(s, r, "utc", whole_day_july), (V{"d"}));
  EXPECT_EQ(window_ids(s, r, "sp", whole_day_july), (V{"f", "d"}));
  EXPECT_EQ(window_ids(s, r, "sp", TimeWindow{22 * 60, 2 * 60, 0, june}), (V{"e", "c", "a"}));

  // A plain daytime window, both masks together.
  EXPECT_EQ(window_ids(s, r, "utc", TimeWindow{8 * 60, 13 * 60, monday, june}), (V{"b"}));
  EXPECT_EQ(window_ids(s, r, "sp", TimeWindow{8 * 60, 13 * 60, monday, june}), (V{"b"}));
  EXPECT_EQ(window_ids(s, r, "sp", TimeWindow{9 * 60, 9 * 60 + 1, 0, 0}), (V{"b"}));
  EXPECT_EQ(window_ids(s, r, "sp", TimeWindow{8 * 60, 9 * 60, 0, 0}), V{});  // end exclusive
}

TYPED_TEST_P(StoreContract, AuxiliaryCriteriaAgreeWithCoreSelection) {
  this->store().put_environment(Environment{"w", "Asia/Kolkata", 1000});  // UTC+05:30
  const RouteKey q = base_route();
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> when(epoch_utc(2022, 1, 1), epoch_utc(2024, 1, 1));
  std::uniform_int_distribution<int> dif(-2, 2);
  std::vector<AuxiliaryRecord> kept;
  for (int i = 0; i < 200; ++i) {
    // Whole seconds, so both stores see exactly the same instants.
    AuxiliaryRecord a = auxiliary("r" + std::to_string(i), "w", q.home, q.goal,
                                  std::floor(when(gen)), dif(gen), 0.5 * i);
    ASSERT_TRUE(this->store().add_auxiliary(a, this->rule_));
    kept.push_back(a);
  }
  std::vector<AuxiliaryCriterion> criteria(5);
  criteria[0].kind = CriterionKind::LatestN;
  criteria[0].latest_n = 7;
  criteria[1].kind = CriterionKind::All;
  criteria[2].kind = CriterionKind::TimeWindow;
  criteria[2].window = TimeWindow{21 * 60 + 30, 3 * 60 + 15, 0b0011111, 0};
  criteria[3].kind = CriterionKind::TimeWindow;
  criteria[3].window = TimeWindow{9 * 60, 17 * 60, 0, 0b000011110000};
  criteria[4].kind = CriterionKind::TimeWindow;
  criteria[4].window = TimeWindow{0, 0, 0b1100000, 0b100000000001};
  for (const AuxiliaryCriterion& c : criteria) {
    const auto expected = select_auxiliary(kept, c, "Asia/Kolkata");
    EXPECT_EQ(ids(this->store().auxiliary_records(q, this->rule_, c)), ids(expected))
        << "criterion " << to_string(c.kind);
  }
}

TYPED_TEST_P(StoreContract, AddAuxiliaryIsIdempotentByTaskId) {
  const RouteKey q = base_route();
  ASSERT_TRUE(this->store().add_auxiliary(auxiliary("t1", "w", q.home, q.goal, 1e9, 1, 3.0),
                                          this->rule_));
  EXPECT_FALSE(this->store().add_auxiliary(auxiliary("t1", "w", q.home, q.goal, 2e9, -1, -3.0),
                                           this->rule_));
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  const auto found = this->store().auxiliary_records(q, this->rule_, all);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].dif_obstacles, 1);
  EXPECT_EQ(found[0].dif_time_s, 3.0);
}

// ---------------------------------------------------------------- auxiliary retention

// The criteria a retention is checked against: latest N below, at and above the cap, all,
// and time windows with and without masks.
std::vector<AuxiliaryCriterion> retention_criteria() {
  std::vector<AuxiliaryCriterion> c(6);
  c[0].kind = CriterionKind::LatestN;
  c[0].latest_n = 7;
  c[1].kind = CriterionKind::LatestN;
  c[1].latest_n = 25;
  c[2].kind = CriterionKind::LatestN;
  c[2].latest_n = 60;
  c[3].kind = CriterionKind::All;
  c[4].kind = CriterionKind::TimeWindow;
  c[4].window = TimeWindow{21 * 60 + 30, 3 * 60 + 15, 0b0011111, 0};
  c[5].kind = CriterionKind::TimeWindow;
  c[5].window = TimeWindow{9 * 60, 17 * 60, 0, 0b000011110000};
  return c;
}

// What each criterion reads from the store equals core's selection over `kept`, record
// for record, and so do its majority-rule statistics (winner, counts, mean DifTime).
void expect_criteria_over(HistoryStore& store, const MatchingRule& rule, const RouteKey& q,
                          const std::vector<AuxiliaryRecord>& kept, const std::string& zone) {
  for (const AuxiliaryCriterion& c : retention_criteria()) {
    const auto expected = select_auxiliary(kept, c, zone);
    const auto found = store.auxiliary_records(q, rule, c);
    EXPECT_EQ(ids(found), ids(expected)) << "criterion " << to_string(c.kind) << " "
                                         << c.latest_n;
    const AuxiliaryCorrection want = apply_majority_rule(expected);
    const AuxiliaryCorrection got = apply_majority_rule(found);
    EXPECT_EQ(got.winner, want.winner) << to_string(c.kind);
    EXPECT_EQ(got.winning, want.winning) << to_string(c.kind);
    EXPECT_EQ(got.records, want.records) << to_string(c.kind);
    EXPECT_NEAR(got.correction_s, want.correction_s, 1e-9) << to_string(c.kind);
  }
}

TYPED_TEST_P(StoreContract, AuxiliaryPerTripCapKeepsTheLatestKAndEachCriterionSeesThem) {
  HistoryStore& s = this->store();
  s.put_environment(Environment{"w", "Asia/Kolkata", 1000});
  const RouteKey q = base_route();
  const RouteKey other = route("w", at(50.0, 0.0), at(60.0, 0.0));
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> when(epoch_utc(2022, 1, 1), epoch_utc(2024, 1, 1));
  std::uniform_int_distribution<int> dif(-2, 2);
  std::vector<AuxiliaryRecord> trip;
  std::vector<AuxiliaryRecord> other_trip;
  for (int i = 0; i < 200; ++i) {
    // Whole seconds; every 9th record shares the previous one's start, so that the cap
    // has ties to break by task id.
    const double t = i % 9 == 8 ? trip.back().started_at_s : std::floor(when(gen));
    AuxiliaryRecord a = auxiliary("r" + std::to_string(i), "w", q.home, q.goal, t, dif(gen),
                                  0.5 * i - 30.0);
    ASSERT_TRUE(s.add_auxiliary(a, this->rule_));
    trip.push_back(a);
  }
  for (int i = 0; i < 30; ++i) {
    AuxiliaryRecord a = auxiliary("o" + std::to_string(i), "w", other.home, other.goal,
                                  std::floor(when(gen)), dif(gen), 1.0 * i);
    ASSERT_TRUE(s.add_auxiliary(a, this->rule_));
    other_trip.push_back(a);
  }
  AuxiliaryRetention cap;
  cap.max_per_trip = 25;
  EXPECT_EQ(s.apply_auxiliary_retention(cap), (200 - 25) + (30 - 25));
  // The latest 25 of each trip, by started_at then task id.
  AuxiliaryCriterion latest_k;
  latest_k.kind = CriterionKind::LatestN;
  latest_k.latest_n = 25;
  const auto kept = select_auxiliary(trip, latest_k, "UTC");
  const auto other_kept = select_auxiliary(other_trip, latest_k, "UTC");
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  EXPECT_EQ(ids(s.auxiliary_records(q, this->rule_, all)), ids(kept));
  EXPECT_EQ(ids(s.auxiliary_records(other, this->rule_, all)), ids(other_kept));
  expect_criteria_over(s, this->rule_, q, kept, "Asia/Kolkata");
  expect_criteria_over(s, this->rule_, other, other_kept, "Asia/Kolkata");
  // Nothing more to remove; a record older than the 25 kept is dropped as it comes, a
  // newer one pushes out the oldest kept.
  EXPECT_EQ(s.apply_auxiliary_retention(cap), 0);
  ASSERT_TRUE(s.add_auxiliary(
      auxiliary("late-old", "w", q.home, q.goal, epoch_utc(2021, 6, 1), 1, 1.0), this->rule_));
  ASSERT_TRUE(s.add_auxiliary(
      auxiliary("late-new", "w", q.home, q.goal, epoch_utc(2024, 6, 1), 1, 1.0), this->rule_));
  EXPECT_EQ(s.apply_auxiliary_retention(cap), 2);
  std::vector<AuxiliaryRecord> now = kept;
  now.pop_back();
  now.insert(now.begin(), auxiliary("late-new", "w", q.home, q.goal, epoch_utc(2024, 6, 1), 1, 1.0));
  EXPECT_EQ(ids(s.auxiliary_records(q, this->rule_, all)), ids(now));
  expect_criteria_over(s, this->rule_, q, now, "Asia/Kolkata");
}

TYPED_TEST_P(StoreContract, AuxiliaryRetentionRemovesRecordsOlderThanTheCutoff) {
  HistoryStore& s = this->store();
  s.put_environment(Environment{"w", "Europe/Berlin", 1000});
  const RouteKey q = base_route();
  RouteKey elsewhere = q;
  elsewhere.environment = "x";
  const double t0 = epoch_utc(2024, 3, 1, 0, 0);
  std::vector<AuxiliaryRecord> trip;
  for (int i = 0; i < 48; ++i) {  // one an hour for two days
    AuxiliaryRecord a = auxiliary("h" + std::to_string(i), "w", q.home, q.goal, t0 + 3600.0 * i,
                                  i % 3 - 1, 0.25 * i);
    ASSERT_TRUE(s.add_auxiliary(a, this->rule_));
    trip.push_back(a);
    ASSERT_TRUE(s.add_auxiliary(auxiliary("x" + std::to_string(i), "x", q.home, q.goal,
                                          t0 + 3600.0 * i, 1, 1.0),
                                this->rule_));
  }
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  // Neither bound set: nothing goes.
  EXPECT_EQ(s.apply_auxiliary_retention(AuxiliaryRetention{}), 0);
  EXPECT_EQ(s.auxiliary_records(q, this->rule_, all).size(), 48u);

  // Started before the cutoff goes; started at it stays. Only environment w's.
  AuxiliaryRetention days;
  days.cutoff_s = t0 + 24 * 3600.0;
  days.environments = {"w"};
  EXPECT_EQ(s.apply_auxiliary_retention(days), 24);
  const std::vector<AuxiliaryRecord> kept(trip.begin() + 24, trip.end());
  EXPECT_EQ(ids(s.auxiliary_records(q, this->rule_, all)), ids(select_auxiliary(kept, all, "UTC")));
  expect_criteria_over(s, this->rule_, q, kept, "Europe/Berlin");
  EXPECT_EQ(s.auxiliary_records(elsewhere, this->rule_, all).size(), 48u);
  EXPECT_EQ(s.apply_auxiliary_retention(days), 0);

  // Both bounds at once, every environment: x loses its first 24 (the cutoff), then w and
  // x keep their latest 10.
  AuxiliaryRetention both;
  both.cutoff_s = t0 + 24 * 3600.0;
  both.max_per_trip = 10;
  EXPECT_EQ(s.apply_auxiliary_retention(both), 14 + 24 + 14);
  const std::vector<AuxiliaryRecord> latest(trip.begin() + 38, trip.end());
  expect_criteria_over(s, this->rule_, q, latest, "Europe/Berlin");
  EXPECT_EQ(s.auxiliary_records(elsewhere, this->rule_, all).size(), 10u);

  // A cutoff after every record empties the trip; its next record is kept.
  AuxiliaryRetention later;
  later.cutoff_s = t0 + 100 * 3600.0;
  EXPECT_EQ(s.apply_auxiliary_retention(later), 20);
  EXPECT_TRUE(s.auxiliary_records(q, this->rule_, all).empty());
  ASSERT_TRUE(s.add_auxiliary(auxiliary("next", "w", q.home, q.goal, t0 + 101 * 3600.0, 1, 2.0),
                              this->rule_));
  EXPECT_EQ(ids(s.auxiliary_records(q, this->rule_, all)), std::vector<std::string>{"next"});
  // The main history is not touched.
  EXPECT_EQ(s.history_size("w"), 0);

  AuxiliaryRetention bad;
  bad.max_per_trip = 0;
  EXPECT_THROW(s.apply_auxiliary_retention(bad), std::invalid_argument);
  bad.max_per_trip = 2147483648LL;
  EXPECT_THROW(s.apply_auxiliary_retention(bad), std::invalid_argument);
  bad.max_per_trip.reset();
  bad.cutoff_s = kNaN;
  EXPECT_THROW(s.apply_auxiliary_retention(bad), std::invalid_argument);
  bad.cutoff_s.reset();
  bad.environments = {""};
  EXPECT_THROW(s.apply_auxiliary_retention(bad), std::invalid_argument);
  EXPECT_EQ(s.auxiliary_records(q, this->rule_, all).size(), 1u);
}

// ---------------------------------------------------------------- tasks

TYPED_TEST_P(StoreContract, TaskLifecycleIsKept) {
  HistoryStore& s = this->store();
  const TaskStarted st = started("task-1", base_route(), 1700000000.25, 130.0);
  EXPECT_FALSE(s.task("task-1").has_value());
  ASSERT_TRUE(s.start_task(st));
  EXPECT_FALSE(s.start_task(st));

  auto row = s.task("task-1");
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->state, TaskState::Started);
  EXPECT_EQ(row->started.robot_id, "robot-1");
  EXPECT_EQ(row->started.route.goal.position.x_m, 10.0);
  EXPECT_EQ(row->started.route.obstacle_signature, "sig-a");
  ASSERT_EQ(row->started.known_obstacles.size(), 2u);
  EXPECT_EQ(row->started.known_obstacles[1].x_m, 3.125);
  EXPECT_EQ(row->started.deadline_s, 130.0);
  EXPECT_NEAR(row->started.started_at_s, 1700000000.25, 1e-6);
  EXPECT_FALSE(row->goal.has_value());
  EXPECT_FALSE(row->prediction.has_value());
  EXPECT_FALSE(row->result.has_value());

  const Prediction prediction = sample_prediction(Mode::Prediction);
  ASSERT_TRUE(s.record_goal(goal_of("task-1"), prediction));
  EXPECT_FALSE(s.record_goal(goal_of("task-1"), prediction));  // already past the goal
  EXPECT_FALSE(s.record_goal(goal_of("nobody"), prediction));
  row = s.task("task-1");
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->state, TaskState::AtGoal);
  ASSERT_TRUE(row->goal.has_value());
  EXPECT_EQ(row->goal->cet_s, 61.3);
  EXPECT_EQ(row->goal->fixed_unknown_outbound, 1);
  EXPECT_EQ(row->goal->moving_unknown_outbound, 2);
  EXPECT_EQ(row->goal->fixed_avoidance_outbound_s, 7.5);
  EXPECT_EQ(row->goal->moving_avoidance_outbound_s, 3.25);
  EXPECT_EQ(row->goal->mean_velocity_outbound_mps, 0.75);
  ASSERT_TRUE(row->prediction.has_value());
  expect_prediction_eq(*row->prediction, prediction);

  TaskResult result = result_of(st, 55.5, 125.25);
  result.fixed_unknown_outbound = 1;
  result.fixed_unknown_return = 2;
  result.moving_unknown_outbound = 2;
  result.end = EndReason::Completed;
  Bookkeeping booking;
  booking.deadline_met = true;
  booking.prediction_correct = false;
  booking.auxiliary_record =
      auxiliary("task-1", "w", st.route.home, st.route.goal, st.started_at_s, 1, 4.5);
  ASSERT_TRUE(s.finish_task(result, booking, this->rule_));
  row = s.task("task-1");
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->state, TaskState::Finished);
  ASSERT_TRUE(row->result.has_value());
  EXPECT_EQ(row->result->partial_time_s, 55.5);
  EXPECT_EQ(row->result->total_time_s, 125.25);
  EXPECT_EQ(row->result->fixed_unknown_return, 2);
  EXPECT_EQ(row->result->moving_unknown_outbound, 2);
  EXPECT_EQ(row->result->mean_velocity_mps, 0.9);
  EXPECT_EQ(row->result->end, EndReason::Completed);
  EXPECT_EQ(row->result->deadline_s, 130.0);
  ASSERT_TRUE(row->prediction_correct.has_value());
  EXPECT_FALSE(*row->prediction_correct);
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  EXPECT_EQ(ids(s.auxiliary_records(base_route(), this->rule_, all)),
            std::vector<std::string>{"task-1"});
  EXPECT_EQ(s.history_size("w"), 0);
}

TYPED_TEST_P(StoreContract, UnknownPredictionTermsStayUnknown) {
  HistoryStore& s = this->store();
  ASSERT_TRUE(s.start_task(started("task-1", base_route(), 1e9)));
  // LEARNING with no history, as core predict() makes it.
  GoalState g;
  g.deadline_s = 120.0;
  g.current_execution_time_s = 61.3;
  g.fixed_unknown_outbound = 1;
  g.moving_unknown_outbound = 2;
  const Prediction learning = predict(g, std::nullopt, PredictionConfig{});
  ASSERT_TRUE(std::isnan(learning.pat_s));
  ASSERT_TRUE(s.record_goal(goal_of("task-1"), learning));
  const auto row = s.task("task-1");
  ASSERT_TRUE(row.has_value() && row->prediction.has_value());
  const Prediction& p = *row->prediction;
  EXPECT_EQ(p.mode, Mode::Learning);
  EXPECT_EQ(p.history_count, 0u);
  for (double unknown : {p.pat_s, p.tat_s, p.tafo_s, p.tafo_formula_s, p.estimated_return_s,
                         p.estimated_return_base_s, p.slack_s}) {
    EXPECT_TRUE(std::isnan(unknown));
  }
  EXPECT_EQ(p.deadline_s, 120.0);
  EXPECT_EQ(p.cet_s, 61.3);
  EXPECT_EQ(p.remaining_s, 120.0 - 61.3);
  EXPECT_EQ(p.tmo_s, 4.0);
  EXPECT_FALSE(p.reduced);
  // The open task comes back the same way after a restart.
  const auto open = s.open_tasks();
  ASSERT_EQ(open.size(), 1u);
  ASSERT_TRUE(open[0].prediction.has_value());
  EXPECT_TRUE(std::isnan(open[0].prediction->slack_s));
  // Infinity is never a term, and PREDICTION mode needs every term.
  ASSERT_TRUE(s.start_task(started("task-2", base_route(), 1e9)));
  Prediction infinite = learning;
  infinite.pat_s = std::numeric_limits<double>::infinity();
  EXPECT_THROW(s.record_goal(goal_of("task-2"), infinite), std::invalid_argument);
  Prediction predicted = learning;
  predicted.mode = Mode::Prediction;
  EXPECT_THROW(s.record_goal(goal_of("task-2"), predicted), std::invalid_argument);
}

TYPED_TEST_P(StoreContract, FinishTaskWritesRecordAndStateTogether) {
  HistoryStore& s = this->store();
  const TaskStarted st = started("task-1", base_route(), 1.7e9);
  ASSERT_TRUE(s.start_task(st));
  const TaskResult result = result_of(st, 50, 100);
  const Bookkeeping booking = book_outcome(result, std::nullopt);
  ASSERT_TRUE(booking.main_record.has_value());

  // A booking that cannot be written is refused whole: no state change, no record.
  Bookkeeping broken = booking;
  broken.main_record->partial_time_s = kNaN;
  EXPECT_THROW(s.finish_task(result, broken, this->rule_), std::invalid_argument);
  EXPECT_EQ(s.task("task-1")->state, TaskState::Started);
  EXPECT_EQ(s.history_size("w"), 0);

  ASSERT_TRUE(s.finish_task(result, booking, this->rule_));
  EXPECT_EQ(s.task("task-1")->state, TaskState::Finished);
  EXPECT_EQ(ids(s.route_records(base_route(), this->rule_)), std::vector<std::string>{"task-1"});

  // Finishing twice writes nothing.
  TaskResult again = result;
  again.total_time_s = 999;
  EXPECT_FALSE(s.finish_task(again, book_outcome(again, std::nullopt), this->rule_));
  EXPECT_EQ(s.task("task-1")->result->total_time_s, 100.0);
  EXPECT_EQ(s.history_size("w"), 1);
  EXPECT_EQ(s.route_records(base_route(), this->rule_)[0].total_time_s, 100.0);
}

// What a finish changed in the main history, for the engine's route cache: the route the
// record joined and, at capacity, the route whose oldest record it replaced; nothing else.
TYPED_TEST_P(StoreContract, FinishReportsTheRoutesWhoseHistoryChanged) {
  HistoryStore& s = this->store();
  s.put_environment(Environment{"w", "UTC", 3});
  const RouteKey a = base_route();
  const RouteKey near_a = route("w", at(0.1, 0.0), at(10.0, 0.1));  // joins a's stored route
  const RouteKey b = route("w", at(0, 0), at(20, 0));
  const RouteKey c = route("w", at(0, 0), at(30, 0));
  ASSERT_TRUE(s.add_history(history("c1", c, 50, 100, 1e9), this->rule_));
  ASSERT_TRUE(s.add_history(history("b1", b, 50, 100, 1e9 + 1), this->rule_));
  auto changes = [&](const FinishReport& r, const RouteKey& k) {
    return std::count_if(r.changed_routes.begin(), r.changed_routes.end(),
                         [&](const RouteKey& changed) { return route_matches(k, changed, this->rule_); });
  };
  auto finish = [&](const std::string& id, const RouteKey& k, double at_s, int fixed = 0) {
    const TaskStarted st = started(id, k, at_s);
    EXPECT_TRUE(s.start_task(st));
    TaskResult result = result_of(st, 50, 100);
    result.fixed_unknown_outbound = fixed;
    Prediction p = sample_prediction(Mode::Prediction);
    return s.finish_task_reporting(result, book_outcome(result, p), this->rule_);
  };

  // Below capacity: the record's route alone, by its stored stations.
  const FinishReport first = finish("a1", near_a, 2e9);
  EXPECT_TRUE(first.written);
  EXPECT_FALSE(first.every_route);
  EXPECT_GE(changes(first, a), 1);
  EXPECT_EQ(changes(first, b), 0);
  EXPECT_EQ(changes(first, c), 0);
  ASSERT_EQ(s.history_size("w"), 3);

  // At capacity: a's record replaces c1, the environment's oldest.
  const FinishReport full = finish("a2", a, 2e9 + 1);
  EXPECT_TRUE(full.written);
  EXPECT_FALSE(full.every_route);
  EXPECT_GE(changes(full, a), 1);
  EXPECT_EQ(changes(full, b), 0);
  EXPECT_EQ(changes(full, c), 1);
  EXPECT_FALSE(s.route_statistics(c, this->rule_).has_value());
  // And the next one replaces b1.
  const FinishReport next = finish("a3", a, 2e9 + 2);
  EXPECT_EQ(changes(next, b), 1);
  EXPECT_EQ(changes(next, c), 0);
  EXPECT_EQ(s.history_size("w"), 3);

  // An auxiliary record only, and a repeated finish: the main history did not change.
  const FinishReport aux = finish("a4", a, 2e9 + 3, 1);
  EXPECT_TRUE(aux.written);
  EXPECT_TRUE(aux.changed_routes.empty());
  EXPECT_FALSE(aux.every_route);
  const TaskResult again = result_of(started("a3", a, 2e9 + 2), 50, 100);
  const FinishReport repeated =
      s.finish_task_reporting(again, book_outcome(again, std::nullopt), this->rule_);
  EXPECT_FALSE(repeated.written);
  EXPECT_TRUE(repeated.changed_routes.empty());
}

TYPED_TEST_P(StoreContract, FinishingAnUnknownTaskRecordsIt) {
  HistoryStore& s = this->store();
  const TaskStarted st = started("lost-start", base_route(), 1.7e9, 140.0);
  const TaskResult result = result_of(st, 50, 100);
  ASSERT_TRUE(s.finish_task(result, book_outcome(result, std::nullopt), this->rule_));
  const auto row = s.task("lost-start");
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->state, TaskState::Finished);
  EXPECT_EQ(row->started.robot_id, "");
  EXPECT_EQ(row->started.deadline_s, 140.0);
  EXPECT_EQ(row->started.route.goal.position.x_m, 10.0);
  ASSERT_TRUE(row->result.has_value());
  EXPECT_EQ(row->result->total_time_s, 100.0);
  EXPECT_FALSE(row->prediction_correct.has_value());
  EXPECT_EQ(s.history_size("w"), 1);
  const EnvironmentSummary sum = s.summary("w");
  EXPECT_EQ(sum.tasks_started, 1u);
  EXPECT_EQ(sum.tasks_finished, 1u);
}

TYPED_TEST_P(StoreContract, OpenTasksAbandonAndSummary) {
  HistoryStore& s = this->store();
  const RouteKey r = base_route();
  ASSERT_TRUE(s.start_task(started("t-late", r, 1.7e9 + 30)));
  ASSERT_TRUE(s.start_task(started("t-early", r, 1.7e9 + 10)));
  ASSERT_TRUE(s.start_task(started("t-mid", r, 1.7e9 + 20)));
  ASSERT_TRUE(s.start_task(started("t-other-env", route("x", at(0, 0), at(1, 0)), 1.7e9)));
  ASSERT_TRUE(s.start_task(started("t-judged", r, 1.7e9 + 40)));
  ASSERT_TRUE(s.start_task(started("t-learn", r, 1.7e9 + 50)));

  ASSERT_TRUE(s.record_goal(goal_of("t-mid"), sample_prediction(Mode::Prediction)));
  ASSERT_TRUE(s.record_goal(goal_of("t-judged"), sample_prediction(Mode::Prediction)));
  ASSERT_TRUE(s.record_goal(goal_of("t-learn"), sample_prediction(Mode::Learning)));

  const TaskResult judged = result_of(started("t-judged", r, 1.7e9 + 40), 50, 100);
  Bookkeeping booking = book_outcome(judged, std::nullopt);
  booking.prediction_correct = true;
  ASSERT_TRUE(s.finish_task(judged, booking, this->rule_));
  const TaskResult learnt = result_of(started("t-learn", r, 1.7e9 + 50), 51, 101);
  ASSERT_TRUE(s.finish_task(learnt, book_outcome(learnt, std::nullopt), this->rule_));

  ASSERT_TRUE(s.abandon_task("t-late"));
  EXPECT_FALSE(s.abandon_task("t-late"));
  EXPECT_FALSE(s.abandon_task("t-judged"));  // already finished
  EXPECT_FALSE(s.abandon_task("nobody"));
  EXPECT_EQ(s.task("t-late")->state, TaskState::Abandoned);

  // Open tasks, oldest start first: at goal or started, all environments.
  std::vector<std::string> open;
  for (const TaskRow& row : s.open_tasks()) open.push_back(row.started.task_id);
  EXPECT_EQ(open, (std::vector<std::string>{"t-other-env", "t-early", "t-mid"}));

  const EnvironmentSummary sum = s.summary("w");
  EXPECT_EQ(sum.environment, "w");
  EXPECT_EQ(sum.tasks_started, 5u);
  EXPECT_EQ(sum.tasks_finished, 2u);
  EXPECT_EQ(sum.predictions, 2u);  // t-mid and t-judged reached the goal in PREDICTION mode
  EXPECT_EQ(sum.learning, 1u);
  EXPECT_EQ(sum.judged, 1u);
  EXPECT_EQ(sum.correct, 1u);
  EXPECT_DOUBLE_EQ(sum.correct_rate, 1.0);
  EXPECT_EQ(sum.abandoned, 1u);
  EXPECT_EQ(sum.rejected_messages, 0u);
  EXPECT_EQ(s.summary("x").tasks_started, 1u);
  const EnvironmentSummary none = s.summary("nowhere");
  EXPECT_EQ(none.environment, "nowhere");
  EXPECT_EQ(none.tasks_started, 0u);
  EXPECT_EQ(none.correct_rate, 0.0);
}

TYPED_TEST_P(StoreContract, ConcurrentWritersAreSerialised) {
  HistoryStore& s = this->store();
  s.put_environment(Environment{"w", "UTC", 50});
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&s, t, this] {
      for (int i = 0; i < 25; ++i) {
        s.add_history(history("t" + std::to_string(t) + "-" + std::to_string(i), base_route(),
                              50, 100, 1e9 + i),
                      this->rule_);
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(s.history_size("w"), 50);
  EXPECT_EQ(s.route_records(base_route(), this->rule_).size(), 50u);
  EXPECT_EQ(s.route_statistics(base_route(), this->rule_)->count, 50u);
}

// ---------------------------------------------------------------- bad input

TYPED_TEST_P(StoreContract, MalformedInputIsRejected) {
  HistoryStore& s = this->store();
  const MatchingRule& rule = this->rule_;
  const RouteKey r = base_route();
  HistoryRecord h = history("t1", r, 50, 100, 1e9);

  auto bad_history = [&](auto change) {
    HistoryRecord copy = h;
    change(copy);
    EXPECT_THROW(s.add_history(copy, rule), std::invalid_argument);
  };
  bad_history([](HistoryRecord& x) { x.task_id.clear(); });
  bad_history([](HistoryRecord& x) { x.route.environment.clear(); });
  bad_history([](HistoryRecord& x) { x.partial_time_s = kNaN; });
  bad_history([](HistoryRecord& x) { x.total_time_s = std::numeric_limits<double>::infinity(); });
  bad_history([](HistoryRecord& x) { x.partial_time_s = 200; });  // PT > TT
  bad_history([](HistoryRecord& x) { x.mean_velocity_mps = -1; });
  bad_history([](HistoryRecord& x) { x.route.home.position.x_m = kNaN; });
  bad_history([](HistoryRecord& x) { x.known_obstacles.push_back(Point{kNaN, 0}); });
  bad_history([](HistoryRecord& x) { x.started_at_s = kNaN; });
  EXPECT_THROW(s.add_history(h, MatchingRule{kNaN}), std::invalid_argument);
  EXPECT_THROW(s.add_history(h, MatchingRule{0.0}), std::invalid_argument);

  AuxiliaryRecord a = auxiliary("a1", "w", r.home, r.goal, 1e9, 1, 2.0);
  a.dif_time_s = kNaN;
  EXPECT_THROW(s.add_auxiliary(a, rule), std::invalid_argument);
  a.dif_time_s = 1.0;
  a.task_id.clear();
  EXPECT_THROW(s.add_auxiliary(a, rule), std::invalid_argument);

  RouteKey nan_query = r;
  nan_query.goal.position.y_m = kNaN;
  EXPECT_THROW(s.route_statistics(nan_query, rule), std::invalid_argument);
  EXPECT_THROW(s.route_records(nan_query, rule), std::invalid_argument);
  AuxiliaryCriterion latest;
  latest.kind = CriterionKind::LatestN;
  EXPECT_THROW(s.auxiliary_records(nan_query, rule, latest), std::invalid_argument);
  latest.latest_n = 0;
  EXPECT_THROW(s.auxiliary_records(r, rule, latest), std::invalid_argument);
  AuxiliaryCriterion window;
  window.kind = CriterionKind::TimeWindow;
  window.window.end_minute = 1440;
  EXPECT_THROW(s.auxiliary_records(r, rule, window), std::invalid_argument);

  EXPECT_THROW(s.put_environment(Environment{"", "UTC", 10}), std::invalid_argument);
  EXPECT_THROW(s.put_environment(Environment{"w", "Mars/Olympus_Mons", 10}),
               std::invalid_argument);
  EXPECT_THROW(s.put_environment(Environment{"w", "UTC", 0}), std::invalid_argument);
  Environment bad_scope{"w", "UTC", 10};
  bad_scope.history_capacity_scope = static_cast<HistoryCapacityScope>(7);
  EXPECT_THROW(s.put_environment(bad_scope), std::invalid_argument);
  EXPECT_THROW(s.set_route_capacity(r, rule, 0), std::invalid_argument);
  EXPECT_THROW(s.environment(""), std::invalid_argument);
  EXPECT_THROW(s.history_size(""), std::invalid_argument);
  EXPECT_THROW(s.summary(""), std::invalid_argument);

  TaskStarted st = started("", r, 1e9);
  EXPECT_THROW(s.start_task(st), std::invalid_argument);
  st = started("t1", r, 1e9, kNaN);
  EXPECT_THROW(s.start_task(st), std::invalid_argument);
  st = started("t1", r, kNaN);
  EXPECT_THROW(s.start_task(st), std::invalid_argument);
  GoalReached g = goal_of("t1");
  g.cet_s = kNaN;
  EXPECT_THROW(s.record_goal(g, sample_prediction(Mode::Learning)), std::invalid_argument);
  Prediction p = sample_prediction(Mode::Prediction);
  p.slack_s = kNaN;
  EXPECT_THROW(s.record_goal(goal_of("t1"), p), std::invalid_argument);
  TaskResult res = result_of(started("t1", r, 1e9), 50, 100);
  res.task_id.clear();
  EXPECT_THROW(s.finish_task(res, Bookkeeping{}, rule), std::invalid_argument);
  res = result_of(started("t1", r, 1e9), 50, 100);
  Bookkeeping other_id = book_outcome(res, std::nullopt);
  other_id.main_record->task_id = "t2";
  EXPECT_THROW(s.finish_task(res, other_id, rule), std::invalid_argument);
  EXPECT_THROW(s.abandon_task(""), std::invalid_argument);
  EXPECT_THROW(s.task(""), std::invalid_argument);

  // Nothing of the above was written.
  EXPECT_EQ(s.history_size("w"), 0);
  EXPECT_FALSE(s.task("t1").has_value());
  EXPECT_TRUE(s.open_tasks().empty());
}

TYPED_TEST_P(StoreContract, ATaskKeepsTheHistorySnapshotItStartedWith) {
  HistoryStore& s = this->store();
  HistorySnapshot snap;
  RouteStatistics st;
  st.count = 7;
  st.pat_s = 41.25;
  st.tat_s = 102.125;
  st.pt_stddev_s = 0.5;
  st.tt_stddev_s = 1.0 / 3.0;  // not exact in decimal: must come back bit for bit
  st.rt_stddev_s = 0.75;
  st.pt_rt_covariance_s2 = -0.0625;
  st.pt_min_s = 40.0;
  st.pt_max_s = 43.5;
  st.tt_min_s = 100.0;
  st.tt_max_s = 104.75;
  st.mean_velocity_mps = 0.8125;
  snap.statistics = st;
  snap.auxiliary_enabled = true;
  snap.criterion.kind = CriterionKind::TimeWindow;
  snap.criterion.window.start_minute = 420;
  snap.criterion.window.end_minute = 570;
  snap.criterion.window.weekday_mask = 0x1f;
  snap.criterion.window.month_mask = 0x801;
  snap.correction = AuxiliaryCorrection{8.0666666666666664, MajorityClass::More, 4, 3};
  snap.option_corrections = {AuxiliaryCorrection{},
                             AuxiliaryCorrection{-2.5, MajorityClass::Fewer, 5, 3}};
  ASSERT_TRUE(s.start_task(started("snap-1", base_route(), 1700000000.0, 130.0), snap));
  ASSERT_TRUE(s.start_task(started("snap-2", base_route(), 1700000001.0, 130.0)));

  const auto row = s.task("snap-1");
  ASSERT_TRUE(row && row->snapshot && row->snapshot->statistics);
  const HistorySnapshot& back = *row->snapshot;
  EXPECT_EQ(back.statistics->count, 7u);
  EXPECT_EQ(back.statistics->pat_s, st.pat_s);
  EXPECT_EQ(back.statistics->tat_s, st.tat_s);
  EXPECT_EQ(back.statistics->tt_stddev_s, st.tt_stddev_s);
  EXPECT_EQ(back.statistics->pt_rt_covariance_s2, st.pt_rt_covariance_s2);
  EXPECT_EQ(back.statistics->tt_max_s, st.tt_max_s);
  EXPECT_EQ(back.statistics->mean_velocity_mps, st.mean_velocity_mps);
  EXPECT_TRUE(back.auxiliary_enabled);
  EXPECT_EQ(back.criterion.kind, CriterionKind::TimeWindow);
  EXPECT_EQ(back.criterion.window.start_minute, 420);
  EXPECT_EQ(back.criterion.window.end_minute, 570);
  EXPECT_EQ(back.criterion.window.weekday_mask, 0x1f);
  EXPECT_EQ(back.criterion.window.month_mask, 0x801);
  EXPECT_EQ(back.correction.correction_s, snap.correction.correction_s);
  EXPECT_EQ(back.correction.winner, MajorityClass::More);
  EXPECT_EQ(back.correction.records, 4u);
  EXPECT_EQ(back.correction.winning, 3u);
  ASSERT_EQ(back.option_corrections.size(), 2u);
  EXPECT_EQ(back.option_corrections[1].winner, MajorityClass::Fewer);
  EXPECT_EQ(back.option_corrections[1].correction_s, -2.5);
  // What a restarted service resumes from.
  bool seen = false;
  for (const TaskRow& open : s.open_tasks()) {
    if (open.started.task_id != "snap-1") continue;
    seen = true;
    ASSERT_TRUE(open.snapshot);
    EXPECT_EQ(open.snapshot->statistics->tat_s, st.tat_s);
  }
  EXPECT_TRUE(seen);
  EXPECT_FALSE(s.task("snap-2")->snapshot.has_value());

  HistorySnapshot bad = snap;
  bad.statistics->pat_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(s.start_task(started("snap-3", base_route(), 1700000002.0, 130.0), bad),
               std::invalid_argument);
  EXPECT_FALSE(s.task("snap-3").has_value());
}

TYPED_TEST_P(StoreContract, TaskStateNamesRoundTrip) {
  for (TaskState st : {TaskState::Started, TaskState::AtGoal, TaskState::Finished,
                       TaskState::Abandoned}) {
    EXPECT_EQ(parse_task_state(to_string(st)), st);
  }
  EXPECT_STREQ(to_string(TaskState::AtGoal), "at_goal");
  EXPECT_THROW(parse_task_state("done"), std::invalid_argument);
}

// Whatever passes the store's checks must never make a later load fail: values up to the
// plausibility ceilings (core Plausibility.hpp) are stored and their statistics computed;
// beyond them (1e308 s, stations at 1e300 m) they are refused with the field.
TYPED_TEST_P(StoreContract, ValuesBeyondTheCeilingsAreRefusedAndNeverBreakALoad) {
  HistoryStore& s = this->store();
  const MatchingRule& rule = this->rule_;
  const RouteKey r = base_route();
  ASSERT_TRUE(s.add_history(history("c1", r, kCeilingTimeS / 2, kCeilingTimeS, 1e9, 2.0), rule));
  ASSERT_TRUE(s.add_history(history("c2", r, 1.0, kCeilingTimeS, 1e9 + 1, kCeilingSpeedMps), rule));
  const RouteKey edge = route("w", at(kCeilingCoordinateM, -kCeilingCoordinateM),
                              at(-kCeilingCoordinateM, kCeilingCoordinateM));
  ASSERT_TRUE(s.add_history(history("c3", edge, 10, 20, 1e9 + 2), rule));
  std::optional<RouteStatistics> st = s.route_statistics(r, rule);
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->count, 2u);
  EXPECT_DOUBLE_EQ(st->tat_s, kCeilingTimeS);
  EXPECT_DOUBLE_EQ(st->pat_s, (kCeilingTimeS / 2 + 1.0) / 2);
  ASSERT_TRUE(s.route_statistics(edge, rule).has_value());

  auto refused = [&](const HistoryRecord& h, const char* field) {
    try {
      s.add_history(h, rule);
      ADD_FAILURE() << "accepted: " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused(history("t1", r, 50, 1e308, 1e9), "history.total_time_s");
  refused(history("t2", r, 1e13, 1e13, 1e9), "history.partial_time_s");
  refused(history("t3", r, 50, 100, 1e9, 1e6), "history.mean_velocity_mps");
  const RouteKey far = route("w", at(1e300, 0), at(1, 1));
  refused(history("t4", far, 50, 100, 1e9), "history.route.home");
  HistoryRecord obstacle = history("t5", r, 50, 100, 1e9);
  obstacle.known_obstacles.push_back(Point{0.0, 1e300});
  refused(obstacle, "history.known_obstacles");
  EXPECT_THROW(s.route_statistics(far, rule), std::invalid_argument);
  EXPECT_THROW(s.route_records(far, rule), std::invalid_argument);
  EXPECT_THROW(s.start_task(started("t6", r, 1e9, 1e308)), std::invalid_argument);
  EXPECT_THROW(s.start_task(started("t7", far, 1e9)), std::invalid_argument);
  AuxiliaryRecord a = auxiliary("a1", "w", r.home, r.goal, 1e9, 1, 1e308);
  EXPECT_THROW(s.add_auxiliary(a, rule), std::invalid_argument);
  TaskResult res = result_of(started("t8", r, 1e9), 50, 100);
  res.total_time_s = 1e308;
  EXPECT_THROW(s.finish_task(res, Bookkeeping{}, rule), std::invalid_argument);

  // The route still loads, unchanged.
  st = s.route_statistics(r, rule);
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->count, 2u);
  EXPECT_EQ(s.route_records(r, rule).size(), 2u);
  EXPECT_EQ(s.history_size("w"), 3);
}

REGISTER_TYPED_TEST_SUITE_P(StoreContract, UnknownEnvironmentIsMadeOnFirstUseWithDefaults,
                            RoutesListEachRouteOfTheEnvironmentWithItsRecordCount,
                            PutEnvironmentCreatesAndUpdates, StatisticsAgreeWithCore,
                            StatisticsOfOneRecordHaveZeroDeviation, NamedStationsMatchByNameOnly,
                            NameOnlyStationsNeverMatchByCoordinates,
                            UnnamedStationsMatchWithinTolerance, RecordJoinsTheFirstMatchingRoute,
                            RecordsComeBackAsStoredOldestFirst,
                            EnvironmentCapacityReplacesItsOldestRecord,
                            EnvironmentScopeLetsABusyRouteEvictAQuietOne,
                            RouteScopeKeepsEachRoutesOwnRecords,
                            RouteCapacityReplacesTheRoutesOldestRecord, LoweringACapacityTrimsAtOnce,
                            AddHistoryIsIdempotentByTaskId,
                            AuxiliaryLatestNIsThePapersTableTwoExample, AuxiliaryAllAndNone,
                            AuxiliaryTiesAreBrokenByTaskId,
                            AuxiliaryTimeWindowIsLocalToTheEnvironment,
                            AuxiliaryCriteriaAgreeWithCoreSelection,
                            AddAuxiliaryIsIdempotentByTaskId,
                            AuxiliaryPerTripCapKeepsTheLatestKAndEachCriterionSeesThem,
                            AuxiliaryRetentionRemovesRecordsOlderThanTheCutoff,
                            TaskLifecycleIsKept,
                            UnknownPredictionTermsStayUnknown,
                            FinishTaskWritesRecordAndStateTogether, FinishingAnUnknownTaskRecordsIt,
                            FinishReportsTheRoutesWhoseHistoryChanged,
                            OpenTasksAbandonAndSummary, ConcurrentWritersAreSerialised,
                            MalformedInputIsRejected, ATaskKeepsTheHistorySnapshotItStartedWith,
                            TaskStateNamesRoundTrip,
                            ValuesBeyondTheCeilingsAreRefusedAndNeverBreakALoad);

#ifdef PUNCTUAL_STORE_CONTRACT_PG
INSTANTIATE_TYPED_TEST_SUITE_P(store_pg, StoreContract, ::testing::Types<PgFactory>);
INSTANTIATE_TYPED_TEST_SUITE_P(store_pg_write_behind, StoreContract,
                               ::testing::Types<WriteBehindFactory<PgFactory>>);
#else
INSTANTIATE_TYPED_TEST_SUITE_P(store_memory, StoreContract, ::testing::Types<MemoryFactory>);
INSTANTIATE_TYPED_TEST_SUITE_P(store_write_behind, StoreContract,
                               ::testing::Types<WriteBehindFactory<MemoryFactory>>);
#endif

}  // namespace
}  // namespace punctual::test
