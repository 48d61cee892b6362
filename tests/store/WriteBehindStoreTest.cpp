// WriteBehindStore: writes are answered at once, survive an outage of the durable store and
// a restart, and reach it in order once it is back. The durable store here is an in-memory
// store behind a switch that makes every call fail as an unreachable PostgreSQL would; the
// same path against a real PostgreSQL that is stopped and started is tested with the
// service's processes (tests/app).

#include <punctual/store/WriteBehindStore.hpp>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include <punctual/core/Outcome.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

#include "StoreTestData.hpp"

namespace punctual::test {
namespace {

using namespace std::chrono_literals;

// A durable store that can be switched off: then every call throws StoreError.
class SwitchedStore final : public HistoryStore {
 public:
  std::atomic<bool> down{false};
  std::atomic<int> refuse_task_id_calls{0};  ///< calls refused as malformed (see start_task)
  MemoryHistoryStore inner;

  void put_environment(const Environment& e) override { up(); inner.put_environment(e); }
  std::optional<Environment> environment(const std::string& id) override {
    up();
    return inner.environment(id);
  }
  void set_route_capacity(const RouteKey& r, const MatchingRule& m,
                          std::optional<std::int64_t> c) override {
    up();
    inner.set_route_capacity(r, m, c);
  }
  std::optional<RouteStatistics> route_statistics(const RouteKey& r,
                                                  const MatchingRule& m) override {
    up();
    return inner.route_statistics(r, m);
  }
  std::vector<HistoryRecord> route_records(const RouteKey& r, const MatchingRule& m) override {
    up();
    return inner.route_records(r, m);
  }
  std::int64_t history_size(const std::string& e) override {
    up();
    return inner.history_size(e);
  }
  std::vector<RouteSummary> routes(const std::string& e) override {
    up();
    return inner.routes(e);
  }
  std::vector<AuxiliaryRecord> auxiliary_records(const RouteKey& r, const MatchingRule& m,
                                                 const AuxiliaryCriterion& c) override {
    up();
    return inner.auxiliary_records(r, m, c);
  }
  bool add_history(const HistoryRecord& r, const MatchingRule& m) override {
    up();
    return inner.add_history(r, m);
  }
  bool add_auxiliary(const AuxiliaryRecord& r, const MatchingRule& m) override {
    up();
    return inner.add_auxiliary(r, m);
  }
  std::int64_t apply_auxiliary_retention(const AuxiliaryRetention& r) override {
    up();
    return inner.apply_auxiliary_retention(r);
  }
  using HistoryStore::start_task;
  bool start_task(const TaskStarted& s, const std::optional<HistorySnapshot>& snap) override {
    up();
    if (s.task_id.rfind("refused-", 0) == 0) {
      ++refuse_task_id_calls;
      throw std::invalid_argument("task_id: refused by this store");
    }
    return inner.start_task(s, snap);
  }
  bool record_goal(const GoalReached& g, const Prediction& p) override {
    up();
    return inner.record_goal(g, p);
  }
  bool finish_task(const TaskResult& r, const Bookkeeping& b, const MatchingRule& m) override {
    up();
    return inner.finish_task(r, b, m);
  }
  FinishReport finish_task_reporting(const TaskResult& r, const Bookkeeping& b,
                                     const MatchingRule& m) override {
    up();
    return inner.finish_task_reporting(r, b, m);
  }
  bool abandon_task(const std::string& id) override {
    up();
    return inner.abandon_task(id);
  }
  std::optional<TaskRow> task(const std::string& id) override {
    up();
    return inner.task(id);
  }
  std::vector<TaskRow> open_tasks() override {
    up();
    return inner.open_tasks();
  }
  EnvironmentSummary summary(const std::string& e) override {
    up();
    return inner.summary(e);
  }
  StoreImage image(std::size_t recent) override {
    up();
    return inner.image(recent);
  }

 private:
  void up() const {
    if (down) throw StoreError("PostgreSQL: connection refused (switched off by the test)");
  }
};

RouteKey the_route() { return route("w", named("dock", 0.0, 0.0), named("shelf", 10.0, 0.0)); }

TaskStarted task_started(const std::string& id, double at_s) {
  return started(id, the_route(), at_s, 130.0);
}

// A whole task with no unknown obstacle: start, goal, finish (a main-history record).
void run_task(HistoryStore& s, const std::string& id, double at_s, double pt_s, double tt_s) {
  ASSERT_TRUE(s.start_task(task_started(id, at_s)));
  GoalReached g;
  g.task_id = id;
  g.robot_id = "robot-1";
  g.cet_s = pt_s;
  g.mean_velocity_outbound_mps = 0.8;
  Prediction p;
  p.mode = Mode::Learning;
  p.deadline_s = 130.0;
  p.cet_s = pt_s;
  p.remaining_s = 130.0 - pt_s;
  ASSERT_TRUE(s.record_goal(g, p));
  TaskResult r;
  r.task_id = id;
  r.route = the_route();
  r.started_at_s = at_s;
  r.deadline_s = 130.0;
  r.partial_time_s = pt_s;
  r.total_time_s = tt_s;
  r.mean_velocity_mps = 0.8;
  r.known_obstacles = {};
  ASSERT_TRUE(s.finish_task(r, book_outcome(r, p), MatchingRule{}));
}

bool eventually_true(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

WriteBehindConfig config_in(const std::string& dir) {
  WriteBehindConfig c;
  c.journal_dir = dir;
  c.retry_min = 5ms;
  c.retry_max = 50ms;
  return c;
}

TEST(WriteBehindStore, AnOutageOfTheDurableStoreLosesNothing) {
  SwitchedStore durable;
  WriteBehindStore store(durable, MatchingRule{}, config_in(scratch_dir("wb-outage")));
  run_task(store, "before", 1.7e9, 40.0, 100.0);
  ASSERT_TRUE(store.flush(5s));
  EXPECT_EQ(durable.inner.history_size("w"), 1);

  durable.down = true;
  for (int i = 0; i < 20; ++i) {
    run_task(store, "during-" + std::to_string(i), 1.7e9 + 1000.0 * (i + 1), 40.0 + i * 0.1,
             100.0 + i * 0.1);
  }
  // Answered at once from memory while the durable store is away.
  EXPECT_EQ(store.history_size("w"), 21);
  EXPECT_EQ(store.route_statistics(the_route(), MatchingRule{})->count, 21u);
  EXPECT_EQ(store.summary("w").tasks_finished, 21u);
  EXPECT_FALSE(store.flush(100ms));
  const WriteBehindStats during = store.stats();
  EXPECT_FALSE(during.durable_up);
  EXPECT_GT(during.retries, 0u);
  EXPECT_EQ(during.pending, 60u);

  durable.down = false;
  ASSERT_TRUE(store.flush(10s));
  EXPECT_TRUE(store.stats().durable_up);
  EXPECT_EQ(durable.inner.history_size("w"), 21);
  EXPECT_EQ(durable.inner.summary("w").tasks_finished, 21u);
  EXPECT_EQ(durable.inner.task("during-19")->state, TaskState::Finished);
  const EnvironmentSummary mine = store.summary("w");
  const EnvironmentSummary theirs = durable.inner.summary("w");
  EXPECT_EQ(mine.tasks_started, theirs.tasks_started);
  EXPECT_EQ(mine.learning, theirs.learning);
}

// What the copy in memory holds (the service's /metrics shows it) stays within its bounds:
// the remembered ended tasks beside the open ones, and the environment's history capacity.
TEST(WriteBehindStore, TheCopyInMemoryStaysWithinTheRememberedTasksAndTheCapacity) {
  SwitchedStore durable;
  Environment env;
  env.id = "w";
  env.history_capacity = 40;
  durable.inner.put_environment(env);
  WriteBehindConfig config = config_in(scratch_dir("wb-bounded"));
  config.remembered_tasks = 25;
  WriteBehindStore store(durable, MatchingRule{}, config);
  for (int i = 0; i < 300; ++i) {
    run_task(store, "t-" + std::to_string(i), 1.7e9 + 100.0 * i, 40.0, 100.0);
  }
  ASSERT_TRUE(store.start_task(task_started("open", 1.7e9 + 1e5)));
  ASSERT_TRUE(store.flush(10s));
  const WriteBehindStats s = store.stats();
  EXPECT_EQ(s.memory_history, 40u);
  EXPECT_EQ(s.memory_tasks, 26u) << "25 ended tasks remembered and the open one";
  EXPECT_EQ(s.memory_auxiliary, 0u);
  EXPECT_EQ(durable.inner.summary("w").tasks_finished, 300u) << "the durable store has all";
}

// store.auxiliary_max_per_trip: the copy drops a trip's oldest record at each insert
// beyond the cap, so what it holds stops growing at a fleet in steady state; a retention
// pass is journaled, and the durable store (which kept every record meanwhile) ends with
// exactly the copy's records, also when the pass was only in the journal at a restart.
TEST(WriteBehindStore, TheAuxiliaryCapBoundsTheCopyAndTheDurableStoreFollowsTheRetention) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-aux-cap");
  const RouteKey a = the_route();
  const RouteKey b = route("w", named("dock", 0.0, 0.0), named("bay", 20.0, 0.0));
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  WriteBehindConfig config = config_in(dir);
  config.auxiliary_max_per_trip = 8;
  {
    WriteBehindStore store(durable, MatchingRule{}, config);
    for (int i = 0; i < 100; ++i) {
      const RouteKey& r = i % 4 == 0 ? b : a;
      ASSERT_TRUE(store.add_auxiliary(auxiliary("x-" + std::to_string(i), "w", r.home, r.goal,
                                                1.7e9 + 60.0 * i, i % 3 - 1, 0.5 * i),
                                      MatchingRule{}));
      EXPECT_LE(store.stats().memory_auxiliary, 16u) << "after " << i + 1 << " inserts";
    }
    ASSERT_TRUE(store.flush(5s));
    EXPECT_EQ(store.stats().memory_auxiliary, 16u);
    EXPECT_EQ(durable.inner.sizes().auxiliary, 100u) << "kept until the retention pass";
    // The pass reports what the cap dropped since the last one: what PostgreSQL removes.
    AuxiliaryRetention pass;
    pass.max_per_trip = 8;
    EXPECT_EQ(store.apply_auxiliary_retention(pass), 84);
    ASSERT_TRUE(store.flush(5s));
    EXPECT_EQ(durable.inner.sizes().auxiliary, 16u);
    for (const RouteKey& r : {a, b}) {
      EXPECT_EQ(ids(durable.inner.auxiliary_records(r, MatchingRule{}, all)),
                ids(store.auxiliary_records(r, MatchingRule{}, all)));
    }
    EXPECT_EQ(store.apply_auxiliary_retention(pass), 0);

    // With the durable store away the pass waits in the journal, across a restart.
    durable.down = true;
    for (int i = 100; i < 110; ++i) {
      ASSERT_TRUE(store.add_auxiliary(auxiliary("x-" + std::to_string(i), "w", a.home, a.goal,
                                                1.7e9 + 60.0 * i, 1, 1.0),
                                      MatchingRule{}));
    }
    EXPECT_EQ(store.apply_auxiliary_retention(pass), 10);
  }
  durable.down = false;
  WriteBehindStore again(durable, MatchingRule{}, config);
  ASSERT_TRUE(again.flush(5s));
  EXPECT_EQ(durable.inner.sizes().auxiliary, 16u);
  EXPECT_EQ(again.stats().memory_auxiliary, 16u);
  const auto kept = ids(durable.inner.auxiliary_records(a, MatchingRule{}, all));
  EXPECT_EQ(kept, ids(again.auxiliary_records(a, MatchingRule{}, all)));
  ASSERT_EQ(kept.size(), 8u);
  EXPECT_EQ(kept.front(), "x-109");
  EXPECT_EQ(kept.back(), "x-102");
}

TEST(WriteBehindStore, WhatTheDurableStoreHadNotTakenIsReplayedAfterARestart) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-restart");
  {
    WriteBehindStore store(durable, MatchingRule{}, config_in(dir));
    durable.down = true;
    run_task(store, "a", 1.7e9, 40.0, 100.0);
    ASSERT_TRUE(store.start_task(task_started("open", 1.7e9 + 500.0)));
    // Destroyed with everything pending: as after a kill, the journal keeps it.
  }
  EXPECT_FALSE(durable.inner.task("a").has_value());
  durable.down = false;
  WriteBehindStore again(durable, MatchingRule{}, config_in(dir));
  EXPECT_EQ(again.stats().replayed, 4u);
  EXPECT_EQ(again.task("a")->state, TaskState::Finished);  // answered before it is written
  ASSERT_EQ(again.open_tasks().size(), 1u);
  ASSERT_TRUE(again.flush(10s));
  EXPECT_EQ(durable.inner.task("a")->state, TaskState::Finished);
  EXPECT_EQ(durable.inner.history_size("w"), 1);
  ASSERT_EQ(durable.inner.open_tasks().size(), 1u);
  EXPECT_EQ(again.summary("w").tasks_started, 2u);
  EXPECT_EQ(again.summary("w").tasks_finished, 1u);

  // Written and compacted: a third start replays nothing and counts nothing twice.
  WriteBehindStore third_owner_check(durable, MatchingRule{}, config_in(scratch_dir("wb-other")));
  EXPECT_EQ(third_owner_check.summary("w").tasks_started, 2u);
}

// Emptying the journal waits for the file system while the engine's appends wait for the
// lock, so a drained journal keeps its written entries until it holds compact_bytes; the
// mark of what was written keeps a restart from replaying them.
TEST(WriteBehindStore, TheJournalIsEmptiedPastCompactBytesAndARestartReplaysNoWrittenEntry) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-compact");
  const std::string journal = dir + "/journal.jsonl";
  {
    WriteBehindStore store(durable, MatchingRule{}, config_in(dir));
    run_task(store, "a", 1.7e9, 40.0, 100.0);
    ASSERT_TRUE(store.flush(5s));
  }
  EXPECT_GT(std::filesystem::file_size(journal), 0u);  // below 1 MiB: kept
  {
    WriteBehindStore again(durable, MatchingRule{}, config_in(dir));
    EXPECT_EQ(again.stats().replayed, 0u);
    EXPECT_EQ(again.summary("w").tasks_started, 1u);
    EXPECT_EQ(again.summary("w").tasks_finished, 1u);
    WriteBehindConfig small = config_in(scratch_dir("wb-compact-small"));
    small.compact_bytes = 1;
    WriteBehindStore emptied(durable, MatchingRule{}, small);
    run_task(emptied, "b", 1.7e9 + 200.0, 40.0, 100.0);
    ASSERT_TRUE(emptied.flush(5s));
    EXPECT_TRUE(eventually_true(
        [&] { return std::filesystem::file_size(small.journal_dir + "/journal.jsonl") == 0; }, 5s));
  }
  EXPECT_EQ(durable.inner.history_size("w"), 2);
  // Appends after a restart count the bytes the journal held already.
  WriteBehindConfig at_start = config_in(dir);
  at_start.compact_bytes = std::filesystem::file_size(journal) + 1;
  WriteBehindStore third(durable, MatchingRule{}, at_start);
  ASSERT_TRUE(third.start_task(task_started("c", 1.7e9 + 400.0)));
  ASSERT_TRUE(third.flush(5s));
  EXPECT_TRUE(eventually_true([&] { return std::filesystem::file_size(journal) == 0; }, 5s));
}

std::uint64_t saved_mark(const std::string& dir) {
  std::uint64_t mark = 0;
  std::ifstream(dir + "/written") >> mark;
  return mark;
}

// The "written" mark is a file replaced whole: at every drain it took an eighth of the
// service's CPU at 3,000 robots. It is saved at most once a second while drained, and when
// the store stops, so that a clean restart replays nothing (a kill replays the last second's
// written entries, harmlessly: AReplayOfEntriesAlreadyWrittenChangesNothing).
TEST(WriteBehindStore, TheWrittenMarkIsSavedAtMostOnceASecondAndWhenTheStoreStops) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-mark");
  {
    WriteBehindStore store(durable, MatchingRule{}, config_in(dir));
    const auto first = std::chrono::steady_clock::now();
    ASSERT_TRUE(store.start_task(task_started("a", 1.7e9)));
    ASSERT_TRUE(store.flush(5s));
    ASSERT_TRUE(eventually_true([&] { return saved_mark(dir) == 1; }, 5s));
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(store.start_task(task_started("b" + std::to_string(i), 1.7e9 + 10.0 * i)));
      ASSERT_TRUE(store.flush(5s));
    }
    if (std::chrono::steady_clock::now() - first < 800ms) {
      EXPECT_EQ(saved_mark(dir), 1u) << "saved again within the second";
    }
    EXPECT_EQ(durable.inner.open_tasks().size(), 6u);
  }
  EXPECT_EQ(saved_mark(dir), 6u);
  WriteBehindStore again(durable, MatchingRule{}, config_in(dir));
  EXPECT_EQ(again.stats().replayed, 0u);
}

TEST(WriteBehindStore, AReplayOfEntriesAlreadyWrittenChangesNothing) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-replay");
  {
    WriteBehindStore store(durable, MatchingRule{}, config_in(dir));
    run_task(store, "a", 1.7e9, 40.0, 100.0);
    ASSERT_TRUE(store.flush(5s));
  }
  // As after a kill between the durable write and the mark of what was written: the
  // journal is written back whole and the mark removed.
  std::ofstream(dir + "/written", std::ios::trunc) << 0 << '\n';
  // The same three entries (start, goal, finish), journaled by a run whose durable store was away.
  std::string lines;
  {
    SwitchedStore other;
    const std::string d = scratch_dir("wb-lines");
    {
      WriteBehindStore w(other, MatchingRule{}, config_in(d));
      other.down = true;
      run_task(w, "a", 1.7e9, 40.0, 100.0);
    }
    std::ifstream in(d + "/journal.jsonl");
    lines.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::ofstream(dir + "/journal.jsonl", std::ios::trunc) << lines;
  WriteBehindStore again(durable, MatchingRule{}, config_in(dir));
  EXPECT_EQ(again.stats().replayed, 3u);
  ASSERT_TRUE(again.flush(5s));
  EXPECT_EQ(durable.inner.history_size("w"), 1);
  EXPECT_EQ(durable.inner.summary("w").tasks_started, 1u);
  EXPECT_EQ(again.summary("w").tasks_started, 1u);
  EXPECT_EQ(again.summary("w").tasks_finished, 1u);
}

TEST(WriteBehindStore, ALineCutByAKillIsNotTaken) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-torn");
  {
    WriteBehindStore store(durable, MatchingRule{}, config_in(dir));
    durable.down = true;
    ASSERT_TRUE(store.start_task(task_started("whole", 1.7e9)));
  }
  std::ofstream(dir + "/journal.jsonl", std::ios::app) << R"({"seq":2,"op":"start_ta)";
  durable.down = false;
  WriteBehindStore again(durable, MatchingRule{}, config_in(dir));
  EXPECT_EQ(again.stats().replayed, 1u);
  ASSERT_TRUE(again.flush(5s));
  EXPECT_TRUE(durable.inner.task("whole").has_value());
  // New entries go on after the cut line's number, and the journal stays readable.
  ASSERT_TRUE(again.start_task(task_started("next", 1.7e9 + 1.0)));
  ASSERT_TRUE(again.flush(5s));
  EXPECT_TRUE(durable.inner.task("next").has_value());
}

TEST(WriteBehindStore, AnEntryTheDurableStoreRefusesIsKeptAsideAndDoesNotBlock) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-refused");
  WriteBehindStore store(durable, MatchingRule{}, config_in(dir));
  ASSERT_TRUE(store.start_task(task_started("refused-1", 1.7e9)));
  ASSERT_TRUE(store.start_task(task_started("after", 1.7e9 + 1.0)));
  ASSERT_TRUE(store.flush(5s));
  EXPECT_EQ(store.stats().failed, 1u);
  EXPECT_EQ(durable.refuse_task_id_calls.load(), 1);
  EXPECT_TRUE(durable.inner.task("after").has_value());
  std::ifstream rejected(dir + "/rejected.jsonl");
  std::string line;
  ASSERT_TRUE(std::getline(rejected, line));
  EXPECT_NE(line.find("refused-1"), std::string::npos);
}

TEST(WriteBehindStore, OneProcessPerJournalDirectory) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-lock");
  WriteBehindStore first(durable, MatchingRule{}, config_in(dir));
  EXPECT_THROW(WriteBehindStore(durable, MatchingRule{}, config_in(dir)), StoreError);
}

TEST(WriteBehindStore, BeyondTheMemoryQueueTheJournalIsTheQueue) {
  SwitchedStore durable;
  WriteBehindConfig c = config_in(scratch_dir("wb-spill"));
  c.max_queued = 3;
  WriteBehindStore store(durable, MatchingRule{}, c);
  durable.down = true;
  for (int i = 0; i < 10; ++i) {
    run_task(store, "t-" + std::to_string(i), 1.7e9 + 1000.0 * i, 40.0, 100.0 + i);
  }
  EXPECT_EQ(store.stats().pending, 30u);
  durable.down = false;
  ASSERT_TRUE(store.flush(10s));
  EXPECT_EQ(durable.inner.history_size("w"), 10);
  // In order: the route's records are those of t-0..t-9, oldest first.
  const auto records = durable.inner.route_records(the_route(), MatchingRule{});
  ASSERT_EQ(records.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(records[i].task_id, "t-" + std::to_string(i));
}

TEST(WriteBehindStore, AJournalRewrittenWhileEntriesArePendingLosesNothing) {
  SwitchedStore durable;
  const std::string dir = scratch_dir("wb-rewrite");
  WriteBehindConfig c = config_in(dir);
  c.rewrite_bytes = 4096;
  {
    WriteBehindStore store(durable, MatchingRule{}, c);
    durable.down = true;
    for (int i = 0; i < 300; ++i) {
      run_task(store, "t-" + std::to_string(i), 1.7e9 + 1000.0 * i, 40.0, 100.0 + i * 0.01);
    }
    durable.down = false;
    // Stopped part way, after at least one rewrite: the rest is in the rewritten journal.
    ASSERT_TRUE(eventually_true([&] { return store.stats().rewrites > 0; }, 10s));
  }
  WriteBehindStore again(durable, MatchingRule{}, c);
  ASSERT_TRUE(again.flush(20s));
  const auto records = durable.inner.route_records(the_route(), MatchingRule{});
  ASSERT_EQ(records.size(), 300u);
  for (int i = 0; i < 300; ++i) EXPECT_EQ(records[i].task_id, "t-" + std::to_string(i));
  EXPECT_EQ(durable.inner.summary("w").tasks_finished, 300u);
}

TEST(WriteBehindStore, AnUnreachableDurableStoreAtStartIsAStoreError) {
  SwitchedStore durable;
  durable.down = true;
  EXPECT_THROW(WriteBehindStore(durable, MatchingRule{}, config_in(scratch_dir("wb-down"))),
               StoreError);
}

}  // namespace
}  // namespace punctual::test
