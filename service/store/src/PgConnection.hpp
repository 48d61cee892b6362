#pragma once
/// A thin libpq wrapper: one connection, its prepared statements, results that free
/// themselves, and errors as StoreError (ConnectionLost when the connection is gone).

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <libpq-fe.h>

#include <punctual/store/HistoryStore.hpp>
#include <punctual/store/PgHistoryStore.hpp>

namespace punctual::store_detail {

/// The connection broke (server gone, backend terminated); the call may be retried after
/// PgConnection::reset().
class ConnectionLost : public StoreError {
 public:
  using StoreError::StoreError;
};

/// A named statement, prepared on every (re)connection.
struct Statement {
  const char* name;
  std::string sql;
};

/// Parameter values in text format; nullopt is SQL NULL.
class PgParams {
 public:
  PgParams& text(const std::string& value);
  PgParams& real(double value);
  PgParams& integer(std::int64_t value);
  PgParams& boolean(bool value);
  PgParams& null();
  PgParams& optional_integer(const std::optional<std::int64_t>& value);
  PgParams& optional_boolean(const std::optional<bool>& value);

  /// Pointers into the values, valid while this object lives and is not changed.
  std::vector<const char*> pointers() const;
  int size() const { return static_cast<int>(values_.size()); }

 private:
  std::vector<std::optional<std::string>> values_;
};

/// A result; frees itself.
class PgResult {
 public:
  explicit PgResult(PGresult* result) : result_(result) {}
  ~PgResult();
  PgResult(PgResult&& other) noexcept;
  PgResult& operator=(PgResult&& other) noexcept;
  PgResult(const PgResult&) = delete;
  PgResult& operator=(const PgResult&) = delete;

  int rows() const;
  bool is_null(int row, int column) const;
  const char* text(int row, int column) const;
  double real(int row, int column) const;
  std::int64_t integer(int row, int column) const;
  bool boolean(int row, int column) const;
  /// The libpq result (null when there is none); still owned by this object.
  PGresult* raw() const { return result_; }

 private:
  PGresult* result_;
};

/// One libpq connection.
class PgConnection {
 public:
  /// Connects; throws StoreError naming the server's complaint when it cannot.
  explicit PgConnection(const PgStoreConfig& config);
  ~PgConnection();
  PgConnection(const PgConnection&) = delete;
  PgConnection& operator=(const PgConnection&) = delete;

  /// Prepares `statements` (again, after a reset).
  void prepare(const std::vector<Statement>& statements);
  /// Runs a prepared statement.
  PgResult exec(const char* name, const PgParams& params);
  /// Runs fixed SQL text with parameters, unprepared (migrations).
  PgResult exec_params(const char* sql, const PgParams& params);
  /// Runs fixed SQL text without parameters (BEGIN, COMMIT, a migration file).
  PgResult exec_sql(const char* sql, const char* what);
  /// Runs prepared statements in libpq's pipeline mode, all sent before any result is read,
  /// followed by one Sync: one round trip, one implicit transaction (all or nothing).
  /// Returns each statement's result in order; throws ConnectionLost when the connection
  /// breaks, StoreError naming the first failed statement otherwise (nothing committed).
  std::vector<PgResult> pipeline(const std::vector<std::pair<const char*, PgParams>>& steps);
  /// True while the connection is usable.
  bool ok() const;
  /// PQreset(); throws StoreError when the server cannot be reached again.
  void reset();
  /// Round trips to the server: statements sent one at a time (prepared statements
  /// excepted), and pipelines (one each, whatever they hold).
  std::uint64_t statements() const { return statements_; }

 private:
  PgResult check(PGresult* result, const char* what);

  PGconn* conn_ = nullptr;
  std::uint64_t statements_ = 0;
};

}  // namespace punctual::store_detail
