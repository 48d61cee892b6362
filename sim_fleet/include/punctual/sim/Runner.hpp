#pragma once
/// The punctual-sim application: runs a scenario for N tasks with a seed, with the fleet
/// manager and the prediction service (full stack over DDS, or the engine in-process), writes
/// one row per task and a picture, and shows progress.

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>

#include <punctual/sim/FleetManager.hpp>
#include <punctual/sim/ServiceLink.hpp>
#include <punctual/sim/Simulation.hpp>

namespace punctual::sim {

/// Where the predictions come from.
enum class ServiceMode : std::uint8_t {
  FullStack = 0,  ///< a running punctual-service over DDS (default)
  InProcess = 1,  ///< the engine linked in, over a memory store
  None = 2,       ///< no service, no fleet manager: the scenario's own task generator
};

/// "full-stack" / "in-process" / "none".
const char* to_string(ServiceMode mode);

/// Most tasks one run may ask for.
constexpr std::size_t kMaxTasks = 100'000'000;

/// Above this many robots a run warns that it will be slow (near or below real time).
constexpr std::size_t kWarnRobots = 100;

/// What to run, filled from the command line.
struct RunConfig {
  std::string scenario;           ///< scenario path or shipped name
  std::size_t tasks = 10;         ///< tasks to run in total; 1..kMaxTasks
  std::uint64_t seed = 1;         ///< random seed
  std::string output;             ///< results file ("-" or empty: standard output)
  /// "auto" (text on a terminal, CSV into a file or a pipe), "csv", "jsonl" or "text".
  std::string format = "auto";
  std::string svg;                ///< SVG picture path (empty: none)
  double max_sim_hours = 1000.0;  ///< stop after this much simulated time, hours; > 0
  bool progress = true;           ///< progress line on the terminal
  /// Turns perception.fleet_known on (fleet-mates are not unknown obstacles; see Scenario).
  bool fleet_known = false;

  ServiceMode service = ServiceMode::FullStack;  ///< see ServiceMode
  /// punctual-service's YAML (deploy/service.yaml): its "dds" section says where the service
  /// is (full stack); its engine settings and environments configure the in-process engine.
  /// Empty: the defaults of an empty file.
  std::string service_config;
  std::optional<int> domain;                       ///< overrides dds.domain_id
  std::optional<std::string> partition;            ///< overrides dds.partition
  /// Overrides dds.environments (comma-separated); over the full stack the simulation
  /// publishes in the partition of the scenario's environment, which must be among them.
  std::optional<std::string> environments;
  std::optional<std::string> discovery;            ///< overrides dds.discovery (comma-separated)
  std::optional<std::string> qos_profiles;         ///< overrides dds.profiles_file
  std::optional<std::string> participant_profile;  ///< overrides dds.participant_profile
  /// DDS Security: a deploy/security/make-pki.sh directory; empty: security off. The service
  /// configuration's own dds.security (the service's identity) is never used here.
  std::string security_dir;
  std::string security_identity = "simulator";  ///< this participant's name in it
  /// Overrides prediction.min_history of the in-process engine (in-process only: over the
  /// full stack the service's own configuration decides).
  std::optional<long long> min_history;
  std::string action = "log";     ///< on a predicted MISS: log, cancel or reassign
  /// Deadline policy (see parse_deadline_policy()); empty: the scenario's.
  std::string deadline;
  /// Prefix of every task id (FleetConfig::run_id; letters, digits, '-', '_', '.', at most
  /// 24). nullopt: a wall-clock stamp over the full stack (a service's store keeps ids from
  /// earlier runs), none in-process.
  std::optional<std::string> run_id;
  double service_timeout_s = 10.0;  ///< longest wait for one answer of the service, s; > 0
  double connect_timeout_s = 30.0;  ///< longest wait to discover the service, s; > 0
  /// Overrides the scenario's tasks.stuck_after_s, seconds; >= 1.
  std::optional<double> stuck_after_s;
  /// Simulated seconds per wall-clock second (e.g. 1: real time, for watching the fleet on
  /// punctual-dashboard); 0: as fast as it runs.
  double pace = 0.0;
};

/// Throws std::invalid_argument naming the field when the config is malformed.
void validate_run_config(const RunConfig& config);

/// A simulation run with its fleet manager and service link, assembled from a RunConfig.
class FleetRun {
 public:
  /// Loads the scenario, connects to (or builds) the service, builds the fleet manager and
  /// the simulation. Throws std::invalid_argument naming the field for a bad config,
  /// ServiceTimeout when the full-stack service cannot be found.
  explicit FleetRun(const RunConfig& config);
  /// The same with a scenario given in code (`config.scenario` is then ignored).
  FleetRun(const RunConfig& config, Scenario scenario);
  ~FleetRun();
  FleetRun(const FleetRun&) = delete;
  FleetRun& operator=(const FleetRun&) = delete;

  /// One step of the simulation, then the fleet's corrective actions. Throws
  /// ServiceTimeout when the service does not answer in time.
  void step();
  /// The simulation.
  Simulation& simulation() { return *sim_; }
  /// The fleet manager; nullptr in ServiceMode::None.
  FleetManager* fleet() { return fleet_.get(); }
  /// The service link; nullptr in ServiceMode::None.
  ServiceLink* link() { return link_.get(); }
  /// What the fleet knows of a finished task (nullopt in ServiceMode::None).
  std::optional<TaskFleetInfo> info(const std::string& task_id) const;

 private:
  std::unique_ptr<EstimateSource> estimates_;
  std::unique_ptr<FleetManager> fleet_;
  std::unique_ptr<ServiceLink> link_;
  std::unique_ptr<Simulation> sim_;
};

/// Runs the simulation; returns the process exit code: 0 all tasks done, 2 stopped early
/// (--max-sim-hours, a signal), 3 a robot was stuck (StuckRobot; the rows so far are
/// written). Progress and a summary go to `log`.
/// `stop` (may be nullptr) ends the run early when set; results so far are written.
int run_simulation(const RunConfig& config, std::ostream& log, const std::atomic<bool>* stop);

}  // namespace punctual::sim
