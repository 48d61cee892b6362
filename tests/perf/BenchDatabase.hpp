#pragma once
/// A database made for one benchmark run through libpq's PG* variables, dropped (WITH
/// FORCE) when it goes; the benches in tests/perf share it.

#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

#include <libpq-fe.h>

namespace punctual::bench {

/// Runs one command (no result rows) on the PG* variables' database; throws
/// std::runtime_error with the server's message.
inline void admin_command(const std::string& sql) {
  PGconn* c = PQconnectdb("");
  if (PQstatus(c) != CONNECTION_OK) {
    const std::string why = PQerrorMessage(c);
    PQfinish(c);
    throw std::runtime_error("PostgreSQL (PG* variables): " + why);
  }
  PGresult* r = PQexec(c, sql.c_str());
  const bool ok = PQresultStatus(r) == PGRES_COMMAND_OK;
  const std::string why = PQresultErrorMessage(r);
  PQclear(r);
  PQfinish(c);
  if (!ok) throw std::runtime_error(sql + ": " + why);
}

/// See the file comment.
class BenchDatabase {
 public:
  /// Creates database `name`; `tool` names the bench in a failed drop's message.
  BenchDatabase(std::string name, std::string tool)
      : name_(std::move(name)), tool_(std::move(tool)) {
    admin_command("CREATE DATABASE " + name_);
  }
  ~BenchDatabase() {
    try {
      admin_command("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", tool_.c_str(), e.what());
    }
  }
  BenchDatabase(const BenchDatabase&) = delete;
  BenchDatabase& operator=(const BenchDatabase&) = delete;

  /// Conninfo of the database (the PG* variables give the rest).
  std::string conninfo() const { return "dbname=" + name_; }

 private:
  std::string name_;
  std::string tool_;
};

}  // namespace punctual::bench
