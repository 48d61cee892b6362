#include <punctual/store/PgHistoryStore.hpp>

#include <exception>
#include <utility>

#include "PgConnection.hpp"

namespace punctual {

struct PgProbe::Connection {
  explicit Connection(const PgStoreConfig& config) : connection(config) {}
  store_detail::PgConnection connection;
};

PgProbe::PgProbe(PgStoreConfig config) : config_(std::move(config)) {
  config_.application_name += "-probe";
}

PgProbe::~PgProbe() = default;

std::optional<std::string> PgProbe::check() {
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    if (!connection_) connection_ = std::make_unique<Connection>(config_);
    connection_->connection.exec_sql("SELECT 1", "probe");
    return std::nullopt;
  } catch (const std::exception& e) {
    connection_.reset();  // the next check connects anew
    return std::string(e.what());
  }
}

}  // namespace punctual
