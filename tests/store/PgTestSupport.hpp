#pragma once
/// Throwaway PostgreSQL databases for the store tests. They reach the server through
/// libpq's PG* environment variables (tests/run.sh runs ctest under pg_virtualenv).
/// When the server is unreachable the tests skip, unless PUNCTUAL_REQUIRE_PG=1: then they
/// fail.

#include <memory>
#include <string>
#include <vector>

#include <punctual/store/HistoryStore.hpp>

namespace punctual::test {

/// True when PUNCTUAL_REQUIRE_PG=1: a missing server is a failure, not a skip.
bool pg_required();

/// A database made for this process (punctual_test_<pid>_<n>), dropped on destruction.
class TestDatabase {
 public:
  /// Creates a fresh database; throws std::runtime_error with libpq's message when the
  /// server cannot be reached.
  TestDatabase();
  ~TestDatabase();
  TestDatabase(const TestDatabase&) = delete;
  TestDatabase& operator=(const TestDatabase&) = delete;

  /// Database name.
  const std::string& name() const { return name_; }
  /// Conninfo for PgHistoryStore: the PG* variables plus this database.
  std::string conninfo() const { return "dbname=" + name_; }
  /// Runs test-side SQL on this database on a separate connection; returns the first column
  /// of every row. Throws std::runtime_error when the statement fails.
  std::vector<std::string> query(const std::string& sql, const std::vector<std::string>& params = {});

 private:
  std::string name_;
};

/// The process's shared database, made on first use (migrated by the first store opened on
/// it); nullptr with `why` set when PostgreSQL is unreachable. Dropped when the tests end.
TestDatabase* shared_database(std::string* why);

/// Empties every table of the shared database except schema_version.
void reset_shared_database();

/// Contract-test factory: a PgHistoryStore on the freshly emptied shared database.
struct PgFactory {
  static bool available(std::string* why) { return shared_database(why) != nullptr; }
  static std::unique_ptr<HistoryStore> make();
};

/// Fails or skips the current test (see pg_required()) when PostgreSQL is unreachable;
/// otherwise binds `db` to the shared database.
#define PUNCTUAL_NEED_PG(db)                                      \
  std::string pg_why_##db;                                        \
  ::punctual::test::TestDatabase* db =                            \
      ::punctual::test::shared_database(&pg_why_##db);            \
  if (db == nullptr) {                                            \
    if (::punctual::test::pg_required()) FAIL() << pg_why_##db;   \
    GTEST_SKIP() << pg_why_##db;                                  \
  }

}  // namespace punctual::test
