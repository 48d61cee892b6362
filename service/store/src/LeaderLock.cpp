#include <punctual/store/LeaderLock.hpp>

#include <algorithm>
#include <exception>
#include <utility>

#include "PgConnection.hpp"

namespace punctual {

using store_detail::PgConnection;
using store_detail::PgParams;

const char* to_string(Leadership leadership) {
  switch (leadership) {
    case Leadership::Held:
      return "held";
    case Leadership::Unknown:
      return "unknown";
    case Leadership::Lost:
      return "lost";
  }
  return "unknown";
}

std::int64_t leader_lock_key(const std::string& environment) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : std::string("punctual-leader:") + environment) {
    h = (h ^ ch) * 1099511628211ULL;
  }
  return static_cast<std::int64_t>(h);
}

struct LeaderLock::Connection {
  explicit Connection(const PgStoreConfig& config) : connection(config) {}
  PgConnection connection;
};

LeaderLock::LeaderLock(PgStoreConfig config, std::vector<std::string> environments)
    : config_(std::move(config)) {
  config_.application_name += "-leader";
  if (environments.empty()) environments.push_back("*");
  std::sort(environments.begin(), environments.end());
  environments.erase(std::unique(environments.begin(), environments.end()), environments.end());
  for (const std::string& env : environments) keys_.push_back(leader_lock_key(env));
}

LeaderLock::~LeaderLock() = default;

bool LeaderLock::take_all() {
  std::vector<std::int64_t> taken;
  for (std::int64_t key : keys_) {
    PgParams p;
    p.integer(key);
    if (connection_->connection.exec_params("SELECT pg_try_advisory_lock($1::bigint)", p)
            .boolean(0, 0)) {
      taken.push_back(key);
      continue;
    }
    for (std::int64_t k : taken) {
      PgParams u;
      u.integer(k);
      connection_->connection.exec_params("SELECT pg_advisory_unlock($1::bigint)", u);
    }
    last_error_ = "held by another instance";
    return false;
  }
  // A counter in the database, not a clock: a leader that starts again within the same
  // second (or on a server whose clock is behind) is still stronger than the one before.
  // Made on first use; two instances making it at once: the loser's attempt fails, and it
  // finds the sequence made on its second attempt.
  for (int attempt = 0;; ++attempt) {
    try {
      connection_->connection.exec_sql(
          "CREATE SEQUENCE IF NOT EXISTS punctual_leader_strength MAXVALUE 2147483647",
          "making the leader strength sequence");
      break;
    } catch (const StoreError&) {
      if (attempt > 0) throw;
    }
  }
  strength_ = static_cast<std::int32_t>(
      connection_->connection
          .exec_sql("SELECT nextval('punctual_leader_strength')", "leader strength")
          .integer(0, 0));
  ++acquisitions_;
  return true;
}

bool LeaderLock::try_acquire() {
  try {
    if (!connection_) connection_ = std::make_unique<Connection>(config_);
    held_ = take_all();
    if (held_) last_error_.clear();
    return held_;
  } catch (const std::exception& e) {
    connection_.reset();  // the next attempt connects anew
    held_ = false;
    last_error_ = e.what();
    return false;
  }
}

Leadership LeaderLock::check() {
  if (connection_) {
    try {
      connection_->connection.exec_sql("SELECT 1", "leader check");
      return Leadership::Held;
    } catch (const std::exception& e) {
      last_error_ = e.what();
      connection_.reset();  // the locks went with it
    }
  }
  try {
    connection_ = std::make_unique<Connection>(config_);
  } catch (const std::exception& e) {
    last_error_ = e.what();
    connection_.reset();
    return Leadership::Unknown;
  }
  try {
    if (take_all()) {
      last_error_.clear();
      return Leadership::Held;
    }
  } catch (const std::exception& e) {
    last_error_ = e.what();
    connection_.reset();
    return Leadership::Unknown;
  }
  held_ = false;
  return Leadership::Lost;
}

void LeaderLock::release() {
  connection_.reset();  // the server releases session locks with the session
  held_ = false;
}

}  // namespace punctual
