#include "PgConnection.hpp"

#include <string>
#include <utility>

#include "StoreText.hpp"

namespace punctual::store_detail {

namespace {

// libpq's message on one line, fit for a log field in double quotes: its inner line
// breaks ("...failed: ...\n\tIs the server running...") become "; " and its quotes single.
std::string trimmed(const char* message) {
  std::string text;
  for (const char* c = message ? message : ""; *c != '\0'; ++c) {
    if (*c == '\n' || *c == '\r') {
      text += "; ";
    } else if (*c == '\t') {
      continue;
    } else {
      text += *c == '"' ? '\'' : *c;
    }
  }
  while (!text.empty() && (text.back() == ' ' || text.back() == ';')) text.pop_back();
  return text.empty() ? "no message from libpq" : text;
}

// Notices (e.g. "relation already exists, skipping") are not errors; keep stderr quiet.
void ignore_notice(void*, const PGresult*) {}

}  // namespace

PgParams& PgParams::text(const std::string& value) {
  values_.emplace_back(value);
  return *this;
}
PgParams& PgParams::real(double value) {
  values_.emplace_back(format_double(value));
  return *this;
}
PgParams& PgParams::integer(std::int64_t value) {
  values_.emplace_back(format_int(value));
  return *this;
}
PgParams& PgParams::boolean(bool value) {
  values_.emplace_back(value ? "true" : "false");
  return *this;
}
PgParams& PgParams::null() {
  values_.emplace_back(std::nullopt);
  return *this;
}
PgParams& PgParams::optional_integer(const std::optional<std::int64_t>& value) {
  return value ? integer(*value) : null();
}
PgParams& PgParams::optional_boolean(const std::optional<bool>& value) {
  return value ? boolean(*value) : null();
}

std::vector<const char*> PgParams::pointers() const {
  std::vector<const char*> pointers;
  pointers.reserve(values_.size());
  for (const auto& v : values_) pointers.push_back(v ? v->c_str() : nullptr);
  return pointers;
}

PgResult::~PgResult() {
  if (result_) PQclear(result_);
}
PgResult::PgResult(PgResult&& other) noexcept : result_(std::exchange(other.result_, nullptr)) {}
PgResult& PgResult::operator=(PgResult&& other) noexcept {
  if (this != &other) {
    if (result_) PQclear(result_);
    result_ = std::exchange(other.result_, nullptr);
  }
  return *this;
}

int PgResult::rows() const { return PQntuples(result_); }
bool PgResult::is_null(int row, int column) const { return PQgetisnull(result_, row, column) != 0; }
const char* PgResult::text(int row, int column) const { return PQgetvalue(result_, row, column); }
double PgResult::real(int row, int column) const { return parse_double(text(row, column)); }
std::int64_t PgResult::integer(int row, int column) const {
  return parse_int(text(row, column));
}
bool PgResult::boolean(int row, int column) const { return text(row, column)[0] == 't'; }

PgConnection::PgConnection(const PgStoreConfig& config) {
  const std::string timeout = std::to_string(config.connect_timeout_s);
  // dbname last: with expand_dbname a full conninfo in it overrides the defaults before it.
  std::vector<const char*> keys = {"connect_timeout", "application_name", "client_encoding"};
  std::vector<const char*> values = {timeout.c_str(), config.application_name.c_str(), "UTF8"};
  if (!config.conninfo.empty()) {
    keys.push_back("dbname");
    values.push_back(config.conninfo.c_str());
  }
  keys.push_back(nullptr);
  values.push_back(nullptr);
  conn_ = PQconnectdbParams(keys.data(), values.data(), 1);
  if (conn_ == nullptr) throw StoreError("PostgreSQL: cannot allocate a connection");
  if (PQstatus(conn_) != CONNECTION_OK) {
    const std::string message = trimmed(PQerrorMessage(conn_));
    PQfinish(conn_);
    conn_ = nullptr;
    throw StoreError("PostgreSQL: cannot connect: " + message);
  }
  PQsetNoticeReceiver(conn_, ignore_notice, nullptr);
}

PgConnection::~PgConnection() {
  if (conn_) PQfinish(conn_);
}

bool PgConnection::ok() const { return conn_ != nullptr && PQstatus(conn_) == CONNECTION_OK; }

void PgConnection::reset() {
  PQreset(conn_);
  if (PQstatus(conn_) != CONNECTION_OK) {
    throw StoreError("PostgreSQL: connection lost and reconnecting failed: " +
                     trimmed(PQerrorMessage(conn_)));
  }
}

PgResult PgConnection::check(PGresult* raw, const char* what) {
  PgResult result(raw);
  const ExecStatusType status = raw ? PQresultStatus(raw) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return result;
  std::string message = raw ? trimmed(PQresultErrorMessage(raw)) : trimmed(PQerrorMessage(conn_));
  if (PQstatus(conn_) != CONNECTION_OK) {
    throw ConnectionLost(std::string("PostgreSQL: connection lost during ") + what + ": " +
                         message);
  }
  const char* state = raw ? PQresultErrorField(raw, PG_DIAG_SQLSTATE) : nullptr;
  if (state) message += std::string(" (SQLSTATE ") + state + ")";
  throw StoreError(std::string("PostgreSQL: ") + what + " failed: " + message);
}

void PgConnection::prepare(const std::vector<Statement>& statements) {
  for (const Statement& s : statements) {
    check(PQprepare(conn_, s.name, s.sql.c_str(), 0, nullptr),
          (std::string("preparing ") + s.name).c_str());
  }
}

PgResult PgConnection::exec(const char* name, const PgParams& params) {
  ++statements_;
  const std::vector<const char*> values = params.pointers();
  return check(PQexecPrepared(conn_, name, params.size(), values.data(), nullptr, nullptr, 0),
               name);
}

PgResult PgConnection::exec_params(const char* sql, const PgParams& params) {
  ++statements_;
  const std::vector<const char*> values = params.pointers();
  return check(
      PQexecParams(conn_, sql, params.size(), nullptr, values.data(), nullptr, nullptr, 0), sql);
}

PgResult PgConnection::exec_sql(const char* sql, const char* what) {
  ++statements_;
  return check(PQexec(conn_, sql), what);
}

std::vector<PgResult> PgConnection::pipeline(
    const std::vector<std::pair<const char*, PgParams>>& steps) {
  auto lost = [this](const std::string& what) {
    const std::string message = trimmed(PQerrorMessage(conn_));
    if (PQstatus(conn_) != CONNECTION_OK) {
      throw ConnectionLost("PostgreSQL: connection lost during " + what + ": " + message);
    }
    throw StoreError("PostgreSQL: " + what + " failed: " + message);
  };
  ++statements_;
  if (PQenterPipelineMode(conn_) != 1) lost("entering pipeline mode");
  // Leaves pipeline mode on every path; a connection left inside it would refuse PQexec.
  struct Leave {
    PGconn* conn;
    ~Leave() {
      if (PQpipelineStatus(conn) == PQ_PIPELINE_OFF) return;
      // Reads what is left up to the sync (a null only ends one statement's results; two
      // in a row: nothing more is coming).
      for (int nulls = 0; nulls < 2 && PQstatus(conn) == CONNECTION_OK;) {
        PGresult* r = PQgetResult(conn);
        if (r == nullptr) {
          ++nulls;
          continue;
        }
        nulls = 0;
        const bool sync = PQresultStatus(r) == PGRES_PIPELINE_SYNC;
        PQclear(r);
        if (sync) break;
      }
      if (PQexitPipelineMode(conn) != 1) PQreset(conn);
    }
  } leave{conn_};
  for (const auto& [name, params] : steps) {
    const std::vector<const char*> values = params.pointers();
    if (PQsendQueryPrepared(conn_, name, params.size(), values.data(), nullptr, nullptr, 0) != 1) {
      lost(std::string("sending ") + name);
    }
  }
  if (PQpipelineSync(conn_) != 1) lost("sending the pipeline's sync");

  std::vector<PgResult> results;
  results.reserve(steps.size());
  std::string first_error;
  for (const auto& step : steps) {
    PgResult result(PQgetResult(conn_));
    PGresult* raw = result.raw();
    if (raw == nullptr) lost(std::string("reading the result of ") + step.first);
    const ExecStatusType status = PQresultStatus(raw);
    if (status == PGRES_FATAL_ERROR && first_error.empty()) {
      first_error = std::string(step.first) + " failed: " + trimmed(PQresultErrorMessage(raw));
      if (const char* state = PQresultErrorField(raw, PG_DIAG_SQLSTATE)) {
        first_error += std::string(" (SQLSTATE ") + state + ")";
      }
    } else if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK &&
               status != PGRES_PIPELINE_ABORTED && status != PGRES_FATAL_ERROR) {
      lost(std::string("reading the result of ") + step.first);
    }
    results.push_back(std::move(result));
    // Each statement's results end with a null.
    if (PGresult* end = PQgetResult(conn_)) {
      PQclear(end);
      lost(std::string("reading the end of ") + step.first);
    }
  }
  PgResult sync(PQgetResult(conn_));
  if (sync.raw() == nullptr || PQresultStatus(sync.raw()) != PGRES_PIPELINE_SYNC) {
    lost("reading the pipeline's sync");
  }
  if (PQexitPipelineMode(conn_) != 1) lost("leaving pipeline mode");
  if (!first_error.empty()) {
    if (PQstatus(conn_) != CONNECTION_OK) {
      throw ConnectionLost("PostgreSQL: connection lost during a pipeline: " + first_error);
    }
    throw StoreError("PostgreSQL: " + first_error);
  }
  return results;
}

}  // namespace punctual::store_detail
