#pragma once
/// Configuration of punctual-service: a YAML file (deploy/service.yaml is the annotated
/// example) with command-line overrides, validated once at start.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <punctual/core/Types.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/engine/EngineConfig.hpp>
#include <punctual/store/PgHistoryStore.hpp>
#include <punctual/store/WriteBehindStore.hpp>

namespace punctual {

/// Everything punctual-service is configured with.
struct ServiceConfig {
  PgStoreConfig database;   ///< YAML "database"
  /// YAML "database.start_wait_s": how long the service waits for PostgreSQL at start
  /// (retrying every second) before it gives up; 0: not at all. Seconds.
  double database_start_wait_s = 0.0;
  /// YAML "store.write_behind": writes go through the journal to PostgreSQL behind the
  /// event path (WriteBehindStore); false: each write waits for PostgreSQL.
  bool write_behind = true;
  /// YAML "store": journal_dir, remembered_tasks, max_queued. An empty journal_dir is
  /// made from $STATE_DIRECTORY (systemd), else /var/tmp, and the database's conninfo
  /// (journal_dir_for()).
  WriteBehindConfig journal;
  /// YAML "store.retention_days": tasks older than this many days leave the tasks table
  /// (PgHistoryStore::apply_task_retention(), schema/README.md "Retention"); the histories
  /// are kept. nullopt (the default): every task is kept. Days, >= 1.
  std::optional<int> retention_days;
  /// YAML "store.retention_interval_s": how often the service applies the retention, s.
  double retention_interval_s = 3600.0;
  /// YAML "store.retention_detach": old partitions are detached (kept as tables of their
  /// own, to archive) instead of dropped.
  bool retention_detach = false;
  /// YAML "store.auxiliary_retention_days": auxiliary records whose started_at (the robots'
  /// clock) is more than this many days before now are removed, at start and every
  /// retention_interval_s (schema/README.md, "Retention of the auxiliary history"). nullopt
  /// (the default): kept whatever their age. Days, >= 1.
  std::optional<int> auxiliary_retention_days;
  /// YAML "store.auxiliary_max_per_trip": each trip (environment, home, goal) keeps only its
  /// latest this many auxiliary records (by started_at, then task id), at every insert in
  /// memory and at each retention pass in PostgreSQL. nullopt (the default): no cap. >= 1,
  /// and at least every configured latest N criterion's N.
  std::optional<std::int64_t> auxiliary_max_per_trip;
  DdsConfig dds;            ///< YAML "dds"
  /// YAML "prediction" (with "predictor"), "probability", "early_warning", "matching" and
  /// each environment's "auxiliary" setting.
  EngineConfig engine;
  /// YAML "environments": created or updated in the store at start.
  std::vector<Environment> environments;
  /// YAML "commands.enabled": apply AuxiliaryCommand samples from the fleet manager. Off by
  /// default: without DDS Security any participant could switch the auxiliary mechanism, so
  /// a command is then refused (logged once per sender and minute, counted as rejected).
  bool commands_enabled = false;
  std::string log_level = "info";  ///< trace, debug, info, warn, error
  /// YAML "metrics.listen": HOST:PORT of the HTTP endpoints /metrics (Prometheus text),
  /// /livez and /readyz (punctual/metrics/MetricsServer.hpp); empty: none (the default).
  std::string metrics_listen;
  DeliveryMode delivery = DeliveryMode::DispatchThread;  ///< YAML "dds.delivery"
  /// YAML "service.standby" (--standby): start as the hot standby of another instance for
  /// the same environments, and take over when it dies (the leader holds a PostgreSQL
  /// advisory lock per environment; README, "High availability"). False: lead at start,
  /// failing when another instance leads these environments.
  bool standby = false;
};

/// Values given on the command line; each set one replaces the file's.
struct ConfigOverrides {
  std::optional<std::string> database;      ///< --database: libpq conninfo
  std::optional<std::string> journal_dir;   ///< --journal-dir: store.journal_dir
  std::optional<double> database_start_wait_s;  ///< --database-start-wait: seconds
  std::optional<int> domain_id;             ///< --domain
  std::optional<std::string> qos_profiles;  ///< --qos-profiles: XML file
  std::optional<std::string> participant_profile;  ///< --participant-profile
  std::optional<std::string> partition;     ///< --partition
  std::optional<std::string> environments;  ///< --environments: ids, comma-separated
  std::optional<std::string> discovery;     ///< --discovery: server locators, comma-separated
  std::optional<std::string> security_dir;  ///< --security-dir: a make-pki.sh directory
  std::optional<std::string> security_identity;  ///< --security-identity: name in it
  std::optional<long long> min_history;     ///< --min-history: records
  std::optional<double> tolerance_m;        ///< --tolerance: metres
  std::optional<std::string> tmo_policy;    ///< --tmo-policy: fixed | observed
  std::optional<double> tmo_per_moving_obstacle_s;  ///< --tmo-per-moving: seconds
  std::optional<std::string> log_level;     ///< --log-level
  std::optional<std::string> predictor;     ///< --predictor: paper | probability
  std::optional<double> risk_threshold;     ///< --risk-threshold: probability.risk_threshold
  std::optional<bool> early_warning;        ///< --early-warning / --no-early-warning
  std::optional<double> early_warning_threshold;  ///< --early-warning-threshold
  std::optional<std::string> metrics_listen;  ///< --metrics-listen: metrics.listen
  std::optional<bool> standby;              ///< --standby: service.standby
};

/// Parses YAML text. Relative file paths in it are taken relative to `base_dir`.
/// Throws std::invalid_argument naming the field ("prediction.min_history: ...") for an
/// unknown key, a value of the wrong type or a malformed value.
ServiceConfig parse_service_config(const std::string& yaml_text,
                                   const std::string& base_dir = ".");

/// Reads and parses a YAML file; relative paths in it are relative to the file's folder.
/// Throws std::invalid_argument (naming the file) when it cannot be read or parsed.
ServiceConfig load_service_config(const std::string& path);

/// Applies command-line overrides. Throws std::invalid_argument naming the flag for a
/// malformed value (e.g. --tmo-policy sometimes).
void apply_overrides(ServiceConfig& config, const ConfigOverrides& overrides);

/// The journal directory a config uses: store.journal_dir, else
/// <$STATE_DIRECTORY or /var/tmp>/punctual-journal/<application name>-<hash of conninfo>,
/// so that services on different databases never share one; a sharded instance's name ends
/// in "-env-<its environments, sorted, joined by +>", so that shards never share one either.
std::string journal_dir_for(const ServiceConfig& config);

/// Throws std::invalid_argument naming the field when the config cannot run.
void validate_config(const ServiceConfig& config);

/// Everything starting the service checks short of connecting to PostgreSQL and DDS:
/// validate_config(), the conninfo's syntax (PQconninfoParse), the security files, and
/// that the QoS profiles file loads and defines the participant and endpoint profiles.
/// Throws std::invalid_argument naming the field. Run by --check-config and at start.
void check_startable(const ServiceConfig& config);

/// "fixed" / "observed"; throws std::invalid_argument for anything else.
TmoPolicy parse_tmo_policy(const std::string& name);

/// What the command line asks for.
struct CommandLine {
  std::optional<ServiceConfig> config;  ///< validated; nullopt: exit with exit_code
  int exit_code = 0;                    ///< for --help (0) or an error (non-zero)
  bool check_only = false;              ///< --check-config: validate and exit
};

/// Parses punctual-service's command line (CLI11): --config FILE plus the overrides.
/// Prints help or a clear error (naming the field) to stderr itself.
CommandLine parse_command_line(int argc, const char* const* argv);

}  // namespace punctual
