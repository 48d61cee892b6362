#include "PgTestSupport.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <punctual/store/PgHistoryStore.hpp>

namespace punctual::test {

namespace {

// A libpq connection for test-side statements.
class Admin {
 public:
  explicit Admin(const std::string& dbname) {
    const char* keys[] = {"connect_timeout", "dbname", nullptr};
    const char* values[] = {"3", dbname.c_str(), nullptr};
    conn_ = PQconnectdbParams(keys, values, 0);
    if (PQstatus(conn_) != CONNECTION_OK) {
      const std::string message = PQerrorMessage(conn_);
      PQfinish(conn_);
      throw std::runtime_error("PostgreSQL unreachable (PG* environment variables): " + message);
    }
  }
  ~Admin() { PQfinish(conn_); }
  Admin(const Admin&) = delete;
  Admin& operator=(const Admin&) = delete;

  std::vector<std::string> query(const std::string& sql, const std::vector<std::string>& params) {
    std::vector<const char*> values;
    for (const std::string& p : params) values.push_back(p.c_str());
    PGresult* r = PQexecParams(conn_, sql.c_str(), static_cast<int>(values.size()), nullptr,
                               values.data(), nullptr, nullptr, 0);
    const ExecStatusType status = PQresultStatus(r);
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      const std::string message = PQresultErrorMessage(r);
      PQclear(r);
      throw std::runtime_error("test SQL failed: " + sql + ": " + message);
    }
    std::vector<std::string> column;
    for (int i = 0; i < PQntuples(r); ++i) column.emplace_back(PQgetvalue(r, i, 0));
    PQclear(r);
    return column;
  }

 private:
  PGconn* conn_ = nullptr;
};

std::string next_name() {
  static std::atomic<int> counter{0};
  return "punctual_test_" + std::to_string(::getpid()) + "_" + std::to_string(++counter);
}

std::mutex shared_mutex;
std::unique_ptr<TestDatabase> shared;
bool shared_tried = false;
std::string shared_error;

// Drops the shared database when the test program ends.
class SharedDatabaseCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::lock_guard<std::mutex> lock(shared_mutex);
    shared.reset();
  }
};

[[maybe_unused]] ::testing::Environment* const cleanup =
    ::testing::AddGlobalTestEnvironment(new SharedDatabaseCleanup);

}  // namespace

bool pg_required() {
  const char* v = std::getenv("PUNCTUAL_REQUIRE_PG");
  return v != nullptr && std::string(v) == "1";
}

TestDatabase::TestDatabase() : name_(next_name()) {
  Admin admin("postgres");
  // The name is made here from digits and underscores only; CREATE DATABASE takes no
  // parameters.
  admin.query("CREATE DATABASE " + name_, {});
}

TestDatabase::~TestDatabase() {
  try {
    Admin admin("postgres");
    admin.query("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)", {});
  } catch (const std::exception&) {
    // The server is gone; pg_virtualenv drops the whole cluster anyway.
  }
}

std::vector<std::string> TestDatabase::query(const std::string& sql,
                                             const std::vector<std::string>& params) {
  Admin admin(name_);
  return admin.query(sql, params);
}

TestDatabase* shared_database(std::string* why) {
  std::lock_guard<std::mutex> lock(shared_mutex);
  if (!shared_tried) {
    shared_tried = true;
    try {
      shared = std::make_unique<TestDatabase>();
    } catch (const std::exception& e) {
      shared_error = e.what();
    }
  }
  if (!shared && why) *why = shared_error;
  return shared.get();
}

void reset_shared_database() {
  TestDatabase* db = shared_database(nullptr);
  if (db == nullptr) return;
  const auto tables = db->query("SELECT to_regclass('history') IS NOT NULL");
  if (tables.at(0) != "t") return;  // not migrated yet
  db->query("TRUNCATE tasks, task_ids, auxiliary, trips, history, routes, environments RESTART IDENTITY");
}

std::unique_ptr<HistoryStore> PgFactory::make() {
  reset_shared_database();
  PgStoreConfig config;
  config.conninfo = shared_database(nullptr)->conninfo();
  return std::make_unique<PgHistoryStore>(config);
}

}  // namespace punctual::test
