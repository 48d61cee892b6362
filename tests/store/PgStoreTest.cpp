// PostgreSQL-only behaviour of PgHistoryStore: migrations, refusal of a newer schema,
// unreachable servers, reconnecting, rollback when a statement fails mid-transaction, and
// the pipelined batches of the write-behind writer.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <punctual/core/Plausibility.hpp>
#include <punctual/store/PgHistoryStore.hpp>

#include "Journal.hpp"
#include "PgTestSupport.hpp"
#include "StoreTestData.hpp"

namespace punctual::test {
namespace {

template <typename Store>
class PgStoreTest : public ::testing::Test {
 protected:
  static PgStoreConfig config_for(const TestDatabase& db, const std::string& app = "punctual") {
    PgStoreConfig config;
    config.conninfo = db.conninfo();
    config.application_name = app;
    return config;
  }

  MatchingRule rule_{};
};

TYPED_TEST_SUITE_P(PgStoreTest);

// A port on 127.0.0.1 that nothing listens on: bound by the kernel's choice, then closed.
int closed_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return 1;
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  return ntohs(addr.sin_port);
}

// Polls `condition` until it holds or `timeout` passes.
template <typename Condition>
bool wait_for(Condition condition, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

// Terminates the backend of application `app` (any database), through a connection to
// `via`, and waits until it is gone.
void kill_backends(TestDatabase& via, const std::string& app) {
  const auto killed = via.query(
      "SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE application_name = $1",
      {app});
  ASSERT_EQ(killed, std::vector<std::string>{"t"}) << "expected one backend of " << app;
  ASSERT_TRUE(wait_for(
      [&] {
        return via.query("SELECT count(*) FROM pg_stat_activity WHERE application_name = $1",
                        {app}) == std::vector<std::string>{"0"};
      },
      std::chrono::seconds(10)));
}

TYPED_TEST_P(PgStoreTest, MigrationsAppliedTwiceAreANoOp) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;
  const std::string versions_sql =
      "SELECT version || ' ' || name || ' ' || applied_at FROM schema_version ORDER BY version";
  const std::string objects_sql =
      "SELECT count(*) FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace "
      "WHERE n.nspname = 'public'";
  {
    PgHistoryStore first(this->config_for(db));
    ASSERT_TRUE(first.add_history(history("t1", route("w", at(0, 0), at(1, 1)), 5, 9, 1e9),
                                  this->rule_));
  }
  const auto versions = db.query(versions_sql);
  const auto objects = db.query(objects_sql);
  ASSERT_EQ(versions.size(), static_cast<std::size_t>(PgHistoryStore::known_schema_version()));
  EXPECT_EQ(versions.front().substr(0, 11), "1 001_init ");

  PgHistoryStore second(this->config_for(db));
  EXPECT_EQ(db.query(versions_sql), versions);  // nothing re-applied
  EXPECT_EQ(db.query(objects_sql), objects);
  EXPECT_EQ(second.history_size("w"), 1);  // and the data is still there
}

TYPED_TEST_P(PgStoreTest, ConcurrentFirstConnectsMigrateOnce) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;
  std::vector<std::thread> threads;
  std::vector<std::string> errors(3);
  for (std::size_t i = 0; i < errors.size(); ++i) {
    threads.emplace_back([&, i] {
      try {
        PgHistoryStore store(this->config_for(db));
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::string& e : errors) EXPECT_EQ(e, "");
  EXPECT_EQ(db.query("SELECT count(*) FROM schema_version"),
            std::vector<std::string>{std::to_string(PgHistoryStore::known_schema_version())});
}

TYPED_TEST_P(PgStoreTest, NewerSchemaIsRefusedNamingBothVersions) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;
  { PgHistoryStore store(this->config_for(db)); }
  const int known = PgHistoryStore::known_schema_version();
  const int newer = known + 41;
  db.query("INSERT INTO schema_version (version, name) VALUES ($1, 'from_the_future')",
           {std::to_string(newer)});
  try {
    PgHistoryStore store(this->config_for(db));
    FAIL() << "a database at schema version " << newer << " was accepted";
  } catch (const StoreError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("version " + std::to_string(newer)), std::string::npos) << message;
    EXPECT_NE(message.find("version " + std::to_string(known)), std::string::npos) << message;
    EXPECT_NE(message.find("newer"), std::string::npos) << message;
  }
  // Refusing changed nothing.
  EXPECT_EQ(db.query("SELECT max(version) FROM schema_version"),
            std::vector<std::string>{std::to_string(newer)});
}

TYPED_TEST_P(PgStoreTest, UnreachableServerIsAStoreError) {
  PgStoreConfig config;
  config.conninfo = "host=127.0.0.1 port=" + std::to_string(closed_port()) + " dbname=none";
  config.connect_timeout_s = 2;
  const auto start = std::chrono::steady_clock::now();
  try {
    PgHistoryStore store(config);
    FAIL() << "connected to a closed port";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot connect"), std::string::npos) << e.what();
    // One line, safe inside a log field in double quotes.
    EXPECT_EQ(std::string(e.what()).find_first_of("\n\""), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));

  config.connect_timeout_s = 0;
  EXPECT_THROW(PgHistoryStore{config}, std::invalid_argument);
}

TYPED_TEST_P(PgStoreTest, ReconnectsAndPreparesAgainAfterTheBackendIsKilled) {
  PUNCTUAL_NEED_PG(shared);
  reset_shared_database();
  const std::string app = "punctual-test-reconnect-" + std::to_string(::getpid());
  PgHistoryStore store(this->config_for(*shared, app));
  const RouteKey r = route("w", at(0, 0), at(10, 0));
  ASSERT_TRUE(store.add_history(history("t1", r, 50, 100, 1e9), this->rule_));
  EXPECT_EQ(store.reconnect_count(), 0u);

  kill_backends(*shared, app);
  // The next call finds the connection broken, resets it, prepares again and retries.
  const auto stats = store.route_statistics(r, this->rule_);
  ASSERT_TRUE(stats.has_value());
  EXPECT_EQ(stats->count, 1u);
  EXPECT_EQ(store.reconnect_count(), 1u);
  // Other prepared statements work on the new connection too.
  EXPECT_TRUE(store.add_history(history("t2", r, 52, 102, 1e9 + 60), this->rule_));
  EXPECT_EQ(store.route_statistics(r, this->rule_)->count, 2u);

  // A write transaction cut by a kill is retried whole.
  kill_backends(*shared, app);
  EXPECT_TRUE(store.start_task(started("task-9", r, 1.7e9)));
  EXPECT_EQ(store.reconnect_count(), 2u);
  EXPECT_EQ(store.task("task-9")->state, TaskState::Started);
  EXPECT_EQ(store.summary("w").tasks_started, 1u);
}

TYPED_TEST_P(PgStoreTest, FailedReconnectIsAStoreErrorAndALaterCallRecovers) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;
  const std::string app = "punctual-test-refused-" + std::to_string(::getpid());
  PgHistoryStore store(this->config_for(db, app));
  ASSERT_EQ(store.history_size("w"), 0);

  shared->query("ALTER DATABASE " + db.name() + " WITH ALLOW_CONNECTIONS false");
  kill_backends(*shared, app);
  try {
    (void)store.history_size("w");
    FAIL() << "a call succeeded while the database refused connections";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("reconnecting failed"), std::string::npos) << e.what();
  }
  shared->query("ALTER DATABASE " + db.name() + " WITH ALLOW_CONNECTIONS true");
  EXPECT_EQ(store.history_size("w"), 0);
  EXPECT_EQ(store.reconnect_count(), 1u);
}

TYPED_TEST_P(PgStoreTest, FinishTaskRollsBackWhenAStatementFails) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;  // its own database: the test alters a table
  PgHistoryStore store(this->config_for(db));
  const RouteKey r = route("w", at(0, 0), at(10, 0));
  const TaskStarted st = started("task-1", r, 1.7e9, 5000.0);
  ASSERT_TRUE(store.start_task(st));
  // The history row, written after the task row in the same transaction, will fail.
  db.query("ALTER TABLE history ADD CONSTRAINT test_pt_limit CHECK (partial_time_s < 1000)");

  const TaskResult slow = result_of(st, 2000, 3000);
  const Bookkeeping booking = book_outcome(slow, std::nullopt);
  ASSERT_TRUE(booking.main_record.has_value());
  try {
    store.finish_task(slow, booking, this->rule_);
    FAIL() << "the failing insert was not reported";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("test_pt_limit"), std::string::npos) << e.what();
  }
  EXPECT_EQ(store.task("task-1")->state, TaskState::Started);
  EXPECT_FALSE(store.task("task-1")->result.has_value());
  EXPECT_EQ(store.history_size("w"), 0);
  EXPECT_EQ(store.summary("w").tasks_finished, 0u);
  EXPECT_EQ(db.query("SELECT count(*) FROM routes"), std::vector<std::string>{"0"});

  // The store is still usable, and the same task can now finish.
  const TaskResult fine = result_of(st, 50, 100);
  EXPECT_TRUE(store.finish_task(fine, book_outcome(fine, std::nullopt), this->rule_));
  EXPECT_EQ(store.task("task-1")->state, TaskState::Finished);
  EXPECT_EQ(store.history_size("w"), 1);
  EXPECT_EQ(store.reconnect_count(), 0u);
}

TYPED_TEST_P(PgStoreTest, CountsStayEqualToTheRows) {
  PUNCTUAL_NEED_PG(shared);
  reset_shared_database();
  PgHistoryStore store(this->config_for(*shared));
  store.put_environment(Environment{"w", "UTC", 7});
  const RouteKey a = route("w", at(0, 0), at(10, 0));
  const RouteKey b = route("w", at(0, 0), at(20, 0));
  store.set_route_capacity(a, this->rule_, 3);
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(store.add_history(
        history("t" + std::to_string(i), i % 3 == 0 ? b : a, 50, 100, 1e9 + i), this->rule_));
  }
  EXPECT_EQ(shared->query("SELECT count(*) FROM history"), std::vector<std::string>{"7"});
  EXPECT_EQ(shared->query("SELECT record_count FROM environments WHERE id = 'w'"),
            std::vector<std::string>{"7"});
  EXPECT_EQ(shared->query("SELECT count(*) FROM routes r WHERE r.record_count <> "
                          "(SELECT count(*) FROM history h WHERE h.route_id = r.id)"),
            std::vector<std::string>{"0"});
  EXPECT_EQ(store.route_records(a, this->rule_).size(), 3u);
}

// A row that holds values beyond the ceilings (written before the store checked them, or by
// hand) never makes a load fail: not its route's statistics or records (it is left out of
// both), and a station at 1e300 m does not break the distance match of the other routes.
TYPED_TEST_P(PgStoreTest, AnOutOfRangeRowAlreadyStoredNeverBreaksALoad) {
  PUNCTUAL_NEED_PG(shared);
  reset_shared_database();
  PgHistoryStore store(this->config_for(*shared));
  const RouteKey r = route("w", at(0, 0), at(10, 0));
  ASSERT_TRUE(store.add_history(history("good-1", r, 50, 100, 1e9), this->rule_));
  ASSERT_TRUE(store.add_history(history("good-2", r, 60, 120, 1e9 + 1), this->rule_));
  shared->query(
      "INSERT INTO history (task_id, environment_id, route_id, partial_time_s, total_time_s, "
      "known_obstacle_count, mean_velocity_mps, known_obstacles, started_at) "
      "SELECT 'poison', environment_id, id, 1e308, 1e308, 0, 1e308, '{}', now() FROM routes");
  shared->query("UPDATE routes SET record_count = record_count + 1");
  shared->query(
      "INSERT INTO routes (environment_id, obstacle_signature, home_name, home_x, home_y, "
      "goal_name, goal_x, goal_y) VALUES ('w', 'sig-a', '', 1e300, -1e300, '', 1.7e308, 0)");

  const std::optional<RouteStatistics> st = store.route_statistics(r, this->rule_);
  ASSERT_TRUE(st.has_value());
  EXPECT_EQ(st->count, 2u);
  EXPECT_DOUBLE_EQ(st->tat_s, 110.0);
  EXPECT_EQ(ids(store.route_records(r, this->rule_)),
            (std::vector<std::string>{"good-1", "good-2"}));
  // Other routes are still found and made (the distance to 1e300 is never squared).
  const RouteKey other = route("w", at(-kCeilingCoordinateM, 0), at(kCeilingCoordinateM, 5));
  ASSERT_TRUE(store.add_history(history("other-1", other, 5, 9, 1e9 + 2), this->rule_));
  EXPECT_EQ(store.route_statistics(other, this->rule_)->count, 1u);
  EXPECT_FALSE(store.route_statistics(route("w", at(5, 5), at(6, 6)), this->rule_).has_value());
}


// ---- batches (HistoryStore::apply_batch, as the write-behind writer calls it) ----

using store_detail::BatchOutcome;
using store_detail::JournalEntry;
using store_detail::JournalOp;

JournalEntry start_entry(const TaskStarted& s) {
  JournalEntry e;
  e.op = JournalOp::StartTask;
  e.started = s;
  return e;
}

JournalEntry finish_entry(const TaskResult& r, const MatchingRule& rule) {
  JournalEntry e;
  e.op = JournalOp::FinishTask;
  e.result = r;
  e.booking = book_outcome(r, std::nullopt);
  e.rule = rule;
  return e;
}

std::vector<BatchOutcome::Kind> kinds(const std::vector<BatchOutcome>& outcomes) {
  std::vector<BatchOutcome::Kind> out;
  for (const BatchOutcome& o : outcomes) out.push_back(o.kind);
  return out;
}

// 59 task writes, an auxiliary record and an abandonment: one pipeline, so one transaction
// (every row written carries the same transaction id, xmin), where one call per entry
// takes one each.
TYPED_TEST_P(PgStoreTest, ABatchOfTaskWritesIsOneTransaction) {
  PUNCTUAL_NEED_PG(shared);
  reset_shared_database();
  PgHistoryStore store(this->config_for(*shared));
  const RouteKey r = route("w", at(0, 0), at(10, 0));
  std::vector<JournalEntry> batch;
  for (int i = 0; i < 30; ++i) {
    const TaskStarted st = started("task-" + std::to_string(i), r, 1.7e9 + 100 * i);
    batch.push_back(start_entry(st));
    if (i < 29) batch.push_back(finish_entry(result_of(st, 50 + i, 100 + i), this->rule_));
  }
  JournalEntry aux;
  aux.op = JournalOp::AddAuxiliary;
  aux.auxiliary = auxiliary("aux-1", "w", at(0, 0), at(10, 0), 1.7e9, 1, 3.5);
  aux.rule = this->rule_;
  batch.push_back(aux);
  JournalEntry abandon;
  abandon.op = JournalOp::AbandonTask;
  abandon.task_id = "task-29";
  batch.push_back(abandon);

  const std::vector<BatchOutcome> outcomes = store.apply_batch(batch);
  EXPECT_EQ(kinds(outcomes),
            std::vector<BatchOutcome::Kind>(batch.size(), BatchOutcome::Kind::Written));
  EXPECT_EQ(shared->query("SELECT count(DISTINCT xmin::text) FROM (SELECT xmin FROM tasks "
                          "UNION ALL SELECT xmin FROM history UNION ALL SELECT xmin FROM "
                          "auxiliary UNION ALL SELECT xmin FROM routes) AS written"),
            std::vector<std::string>{"1"});
  EXPECT_EQ(store.history_size("w"), 29);
  EXPECT_EQ(store.summary("w").tasks_finished, 29u);
  EXPECT_EQ(store.task("task-29")->state, TaskState::Abandoned);
  const AuxiliaryCriterion all{CriterionKind::All, 5, {}};
  EXPECT_EQ(store.auxiliary_records(r, this->rule_, all).size(), 1u);
  EXPECT_EQ(store.reconnect_count(), 0u);

  // A replay of the same batch is harmless: every entry is taken, nothing changes.
  const std::vector<BatchOutcome> again = store.apply_batch(batch);
  EXPECT_EQ(kinds(again), kinds(outcomes));
  EXPECT_EQ(store.history_size("w"), 29);
  EXPECT_EQ(shared->query("SELECT count(*) FROM tasks"), std::vector<std::string>{"30"});
}

// The pipeline is all or nothing: when the database refuses one entry (here a constraint
// added by the test), the batch is tried one by one; what comes before the entry is
// written, the entry is reported unavailable (to be retried), nothing after it is written.
TYPED_TEST_P(PgStoreTest, ABatchStopsAtTheEntryTheDatabaseDoesNotTake) {
  PUNCTUAL_NEED_PG(shared);
  TestDatabase db;  // its own database: the test alters a table
  PgHistoryStore store(this->config_for(db));
  db.query("ALTER TABLE tasks ADD CONSTRAINT test_no_poison CHECK (task_id <> 'poison')");
  const RouteKey r = route("w", at(0, 0), at(10, 0));
  const std::vector<JournalEntry> batch = {start_entry(started("before", r, 1.7e9)),
                                           start_entry(started("poison", r, 1.7e9 + 1)),
                                           start_entry(started("after", r, 1.7e9 + 2))};
  const std::vector<BatchOutcome> outcomes = store.apply_batch(batch);
  ASSERT_EQ(kinds(outcomes), (std::vector<BatchOutcome::Kind>{BatchOutcome::Kind::Written,
                                                              BatchOutcome::Kind::Unavailable}));
  EXPECT_NE(outcomes[1].error.find("test_no_poison"), std::string::npos) << outcomes[1].error;
  EXPECT_TRUE(store.task("before").has_value());
  EXPECT_FALSE(store.task("poison").has_value());
  EXPECT_FALSE(store.task("after").has_value());

  // Once the database takes it, the rest follows.
  db.query("ALTER TABLE tasks DROP CONSTRAINT test_no_poison");
  const std::vector<JournalEntry> rest(batch.begin() + 1, batch.end());
  EXPECT_EQ(kinds(store.apply_batch(rest)),
            std::vector<BatchOutcome::Kind>(2, BatchOutcome::Kind::Written));
  EXPECT_TRUE(store.task("after").has_value());
}

// A malformed entry is refused on its own (it would never be taken); the entries around it
// are written, in the same pipeline; settings between task writes are written in order.
TYPED_TEST_P(PgStoreTest, ABatchRefusesAMalformedEntryAndWritesTheOthers) {
  PUNCTUAL_NEED_PG(shared);
  reset_shared_database();
  PgHistoryStore store(this->config_for(*shared));
  const RouteKey r = route("w", at(0, 0), at(10, 0));
  TaskStarted bad = started("bad", r, 1.7e9);
  bad.task_id.clear();
  JournalEntry env;
  env.op = JournalOp::PutEnvironment;
  env.environment = Environment{"w", "UTC", 5};
  const std::vector<JournalEntry> batch = {start_entry(started("a", r, 1.7e9)),
                                           start_entry(bad), env,
                                           start_entry(started("b", r, 1.7e9 + 1))};
  const std::vector<BatchOutcome> outcomes = store.apply_batch(batch);
  EXPECT_EQ(kinds(outcomes),
            (std::vector<BatchOutcome::Kind>{BatchOutcome::Kind::Written,
                                             BatchOutcome::Kind::Refused,
                                             BatchOutcome::Kind::Written,
                                             BatchOutcome::Kind::Written}));
  EXPECT_TRUE(store.task("a").has_value());
  EXPECT_TRUE(store.task("b").has_value());
  EXPECT_EQ(store.environment("w")->history_capacity, 5);
}

// A batch sent on a connection the server has dropped is sent again once reconnected.
TYPED_TEST_P(PgStoreTest, ABatchIsSentAgainAfterTheBackendIsKilled) {
  PUNCTUAL_NEED_PG(shared);
  reset_shared_database();
  const std::string app = "punctual-batch-" + std::to_string(::getpid());
  PgHistoryStore store(this->config_for(*shared, app));
  const RouteKey r = route("w", at(0, 0), at(10, 0));
  ASSERT_TRUE(store.start_task(started("first", r, 1.7e9)));
  kill_backends(*shared, app);
  const TaskStarted st = started("second", r, 1.7e9 + 1);
  const std::vector<BatchOutcome> outcomes =
      store.apply_batch({start_entry(st), finish_entry(result_of(st, 40, 90), this->rule_)});
  EXPECT_EQ(kinds(outcomes), std::vector<BatchOutcome::Kind>(2, BatchOutcome::Kind::Written));
  EXPECT_EQ(store.task("second")->state, TaskState::Finished);
  EXPECT_EQ(store.reconnect_count(), 1u);
}

REGISTER_TYPED_TEST_SUITE_P(PgStoreTest, MigrationsAppliedTwiceAreANoOp,
                            ConcurrentFirstConnectsMigrateOnce,
                            NewerSchemaIsRefusedNamingBothVersions, UnreachableServerIsAStoreError,
                            ReconnectsAndPreparesAgainAfterTheBackendIsKilled,
                            FailedReconnectIsAStoreErrorAndALaterCallRecovers,
                            FinishTaskRollsBackWhenAStatementFails, CountsStayEqualToTheRows,
                            AnOutOfRangeRowAlreadyStoredNeverBreaksALoad,
                            ABatchOfTaskWritesIsOneTransaction,
                            ABatchStopsAtTheEntryTheDatabaseDoesNotTake,
                            ABatchRefusesAMalformedEntryAndWritesTheOthers,
                            ABatchIsSentAgainAfterTheBackendIsKilled);

INSTANTIATE_TYPED_TEST_SUITE_P(store_pg, PgStoreTest, ::testing::Types<PgHistoryStore>);

}  // namespace
}  // namespace punctual::test
