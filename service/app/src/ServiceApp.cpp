#include <punctual/app/ServiceApp.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <csignal>
#include <functional>
#include <memory>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>
#include <algorithm>

#include <pthread.h>
#include <signal.h>
#include <time.h>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Printable.hpp>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsCommands.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/metrics/MetricsServer.hpp>
#include <punctual/metrics/PrometheusMetrics.hpp>
#include <punctual/store/PgHistoryStore.hpp>
#include <punctual/store/WriteBehindStore.hpp>

namespace punctual {

namespace {

// Runs a job every `period` on its own thread, until destroyed.
class Ticker {
 public:
  Ticker(std::chrono::milliseconds period, std::function<void()> job)
      : period_(period), job_(std::move(job)), thread_([this] { run(); }) {}
  ~Ticker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  Ticker(const Ticker&) = delete;
  Ticker& operator=(const Ticker&) = delete;

 private:
  void run() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, period_, [this] { return stopping_; })) {
      lock.unlock();
      job_();
      lock.lock();
    }
  }
  std::chrono::milliseconds period_;
  std::function<void()> job_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::thread thread_;  ///< last: starts once the rest is set
};

}  // namespace

std::shared_ptr<spdlog::logger> make_service_logger(const std::string& level) {
  spdlog::level::level_enum lvl = spdlog::level::info;
  if (level == "trace") {
    lvl = spdlog::level::trace;
  } else if (level == "debug") {
    lvl = spdlog::level::debug;
  } else if (level == "info") {
    lvl = spdlog::level::info;
  } else if (level == "warn") {
    lvl = spdlog::level::warn;
  } else if (level == "error") {
    lvl = spdlog::level::err;
  } else {
    throw std::invalid_argument("logging.level: unknown level '" + level + "'");
  }
  auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>("punctual", sink);
  // logfmt: one event per line, key=value pairs, machine-readable and greppable.
  logger->set_pattern("ts=%Y-%m-%dT%H:%M:%S.%e%z level=%l logger=%n %v");
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);
  return logger;
}

namespace {

// At most one log line per sender and interval; remembers a bounded number of senders.
class SenderLogLimit {
 public:
  explicit SenderLogLimit(std::chrono::steady_clock::duration interval) : interval_(interval) {}

  bool should_log(const std::string& sender, std::chrono::steady_clock::time_point now) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = last_.find(sender);
    if (it != last_.end() && now - it->second < interval_) return false;
    if (last_.size() >= 1024) last_.clear();  // a sender flood: start over, still bounded
    last_[sender] = now;
    return true;
  }

 private:
  std::chrono::steady_clock::duration interval_;
  std::mutex mutex_;
  std::map<std::string, std::chrono::steady_clock::time_point> last_;
};

}  // namespace

class ServiceApp::Impl {
 public:
  Impl(const ServiceConfig& config, std::shared_ptr<spdlog::logger> logger, ServiceRole role)
      : log(std::move(logger)) {
    std::string shards;
    for (const std::string& e : config.dds.environments) shards += (shards.empty() ? "" : ",") + e;
    std::string servers;
    for (const std::string& d : config.dds.discovery) servers += (servers.empty() ? "" : ",") + d;
    log->info("event=partitions environments=\"{}\" discovery=\"{}\"", printable(shards),
              printable(servers.empty() ? std::string("multicast") : servers));
    log->info("event=starting domain={} partition=\"{}\" min_history={} tolerance_m={} "
              "tmo_policy={} predictor={} risk_threshold={} early_warning={} commands={} "
              "accept_unknown_environments={}",
              config.dds.domain_id, printable(config.dds.partition),
              config.engine.prediction.min_history,
              config.engine.matching.tolerance_m,
              config.engine.prediction.tmo_policy == TmoPolicy::Fixed ? "fixed" : "observed",
              to_string(config.engine.predictor), config.engine.probability.risk_threshold,
              config.engine.early_warning.enabled, config.commands_enabled,
              config.engine.accept_unknown_environments);
    if (!config.metrics_listen.empty()) start_metrics(config);
    set_phase("waiting for PostgreSQL");
    database = connect(config);
    if (role.lock != nullptr && !role.lock->held()) lead(config, *role.lock);
    set_phase("loading the histories");
    if (config.write_behind) {
      WriteBehindConfig journal = config.journal;
      journal.journal_dir = journal_dir_for(config);
      journal.auxiliary_max_per_trip = config.auxiliary_max_per_trip;
      log->info("event=write_behind journal_dir=\"{}\"", printable(journal.journal_dir));
      write_behind =
          std::make_unique<WriteBehindStore>(*database, config.engine.matching, journal, log);
      store = write_behind.get();
    } else {
      store = database.get();
    }
    if (write_behind && metrics) {
      write_behind->set_write_observer(
          [m = metrics.get()](std::chrono::duration<double> took) { m->store_write(took); });
    }
    // Sharded (dds.environments): of the configured environments, only those this instance
    // owns are its own (rows, summaries, accepted tasks); another instance owns the rest.
    const auto owned = [own = config.dds.environments](const std::string& id) {
      return own.empty() || std::find(own.begin(), own.end(), id) != own.end();
    };
    for (const std::string& id : config.dds.environments) {
      const bool listed = std::any_of(config.environments.begin(), config.environments.end(),
                                      [&id](const Environment& e) { return e.id == id; });
      if (!listed && !config.engine.accept_unknown_environments) {
        log->warn("event=environment_not_configured environment={} (dds.environments names it, "
                  "environments does not: its tasks are refused unless the store has it)",
                  printable(id));
      }
    }
    for (const Environment& env : config.environments) {
      if (owned(env.id)) store->put_environment(env);
    }
    if (config.retention_days) {
      set_phase("applying the tasks table's retention");
      apply_retention(*config.retention_days, config.retention_detach);
      retention = std::make_unique<Ticker>(
          std::chrono::milliseconds(static_cast<long long>(config.retention_interval_s * 1000.0)),
          [this, days = *config.retention_days, detach = config.retention_detach] {
            apply_retention(days, detach);
          });
    }
    if (config.auxiliary_retention_days || config.auxiliary_max_per_trip) {
      set_phase("applying the auxiliary history's retention");
      apply_auxiliary_retention(config.auxiliary_retention_days, config.auxiliary_max_per_trip,
                                config.dds.environments);
      auxiliary_retention = std::make_unique<Ticker>(
          std::chrono::milliseconds(static_cast<long long>(config.retention_interval_s * 1000.0)),
          [this, days = config.auxiliary_retention_days, cap = config.auxiliary_max_per_trip,
           shards = config.dds.environments] { apply_auxiliary_retention(days, cap, shards); });
    }
    set_phase("creating the DDS participant");
    participant = role.participant ? std::move(role.participant)
                                   : std::make_unique<DdsParticipant>(config.dds);
    if (const auto caps = kernel_socket_buffer_caps()) {
      if (const auto warning = socket_buffer_warning(participant->socket_buffers(), *caps)) {
        log->warn("event=socket_buffer_capped reason=\"{}\"", *warning);
      }
    }
    DdsServiceOutputOptions topics;
    topics.early_warning = config.engine.early_warning.enabled;
    if (role.lock != nullptr) topics.ownership_strength = role.lock->strength();
    if (role.output) {
      output = std::move(role.output);
      output->set_ownership_strength(topics.ownership_strength);
    } else {
      output = std::make_unique<DdsServiceOutputWriter>(*participant, topics);
    }
    ServiceOutputSink* sink = output.get();
    if (role.published) {
      takeover = std::make_unique<TakeoverOutput>(*output, role.published);
      sink = takeover.get();
    }
    EngineConfig engine_config = config.engine;
    if (role.published) {
      std::shared_ptr<const PublishedByLeader> led = role.published;
      engine_config.leader_prediction = [led](const std::string& task_id) {
        return led->prediction(task_id);
      };
    }
    engine_config.auxiliary_max_per_trip = config.auxiliary_max_per_trip;
    for (const Environment& env : config.environments) {
      if (owned(env.id)) engine_config.environments.insert(env.id);
    }
    engine_config.owned_environments.insert(config.dds.environments.begin(),
                                            config.dds.environments.end());
    set_phase("resuming the tasks in flight");
    engine = std::make_unique<PredictionEngine>(*store, *sink, engine_config, log,
                                                metrics.get());
    dispatcher = std::make_unique<DdsDispatcher>(config.delivery, [this](const std::string& what) {
      log->error("event=callback_failed error=\"{}\"", printable(what));
    });
    auto rejected = [this](const std::string& reason) { engine->on_undecodable(reason); };
    events = std::make_unique<DdsAgentEventReader>(
        *participant, *engine, *dispatcher,
        [this](const std::string& robot_id) {
          log->warn("event=agent_lost robot={}", printable(robot_id));
          engine->on_agent_lost(robot_id);
        },
        rejected);
    CommandCallbacks callbacks;
    // A fleet manager of every environment (partition <partition>/env/*) reaches every
    // sharded instance: one that does not own the command's or the request's environment
    // leaves it to the one that does (no reply that would race the owner's).
    const bool sharded = !config.dds.environments.empty();
    if (config.commands_enabled) {
      callbacks.on_auxiliary = [this, sharded, owned](const AuxiliaryCommand& c) {
        if (sharded && !owned(c.environment)) return;
        engine->on_auxiliary_command(c);
      };
    } else {
      // Refused, counted, and logged at most once a minute per sender (a flood of commands
      // must not flood the log).
      callbacks.on_auxiliary_from = [this, sharded, owned](const AuxiliaryCommand& c,
                                                           const std::string& sender) {
        if (sharded && !owned(c.environment)) return;
        engine->on_refused_command(c, sender, "commands are off (commands.enabled: false)",
                                   refusals.should_log(sender, std::chrono::steady_clock::now()));
      };
    }
    callbacks.on_estimate_request = [this, sharded, owned](const EstimateRequest& r) {
      if (sharded && !owned(r.route.environment)) return;
      engine->on_estimate_request(r);
    };
    commands = std::make_unique<DdsCommandReader>(*participant, callbacks, *dispatcher, rejected);
    // Dashboards that join later get these from the TRANSIENT_LOCAL summary topic.
    for (const Environment& env : config.environments) {
      if (owned(env.id)) engine->add_environment(env.id);
    }
    engine->publish_summaries();
    // A replaced task of a robot that sends nothing more still ends after its grace.
    ticker = std::make_unique<Ticker>(std::chrono::seconds(1), [this] {
      try {
        engine->expire_replaced();
      } catch (const std::exception& e) {
        log->error("event=callback_failed error=\"{}\"", printable(e.what()));
      }
    });
    if (takeover) {
      log->info("event=taken_over tasks_in_flight={} not_republished={}",
                engine->tasks_in_flight(), takeover->skipped());
    }
    log->info("event=ready tasks_in_flight={}", engine->tasks_in_flight());
    ready.store(true);
  }

  // Old tasks leave the tasks table (a failure is logged; the next run tries again).
  void apply_retention(int days, bool detach) {
    try {
      const TaskRetention r = database->apply_task_retention(days, detach);
      log->info("event=task_retention retention_days={} partitions_made={} "
                "partitions_{}={} tasks_removed={} open_tasks_removed={}",
                days, r.partitions_made, detach ? "detached" : "dropped", r.partitions_removed,
                r.tasks_removed, r.open_removed);
    } catch (const std::exception& e) {
      log->error("event=store_failed op=task_retention error=\"{}\"", printable(e.what()));
    }
  }

  // Old and surplus auxiliary records leave the history the service reads (the write-behind
  // copy at once, PostgreSQL behind it; or PostgreSQL itself), of the environments this
  // instance owns (a shard's), else of every environment. A failure is logged; the next run
  // tries again.
  void apply_auxiliary_retention(std::optional<int> days, std::optional<std::int64_t> cap,
                                 const std::vector<std::string>& environments) {
    AuxiliaryRetention r;
    if (days) {
      const double now_s = std::chrono::duration<double>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
      r.cutoff_s = now_s - 86400.0 * *days;
    }
    r.max_per_trip = cap;
    r.environments = environments;
    try {
      const std::int64_t removed = store->apply_auxiliary_retention(r);
      if (metrics) metrics->auxiliary_records_removed(removed);
      // The engine's cached routes may hold corrections over records now gone (the pass at
      // start runs before the engine exists; `ready` is set once it does).
      if (removed > 0 && ready.load()) engine->on_auxiliary_history_trimmed();
      log->info("event=auxiliary_retention auxiliary_retention_days={} "
                "auxiliary_max_per_trip={} environments=\"{}\" records_removed={} store={}",
                days ? std::to_string(*days) : std::string("none"),
                cap ? std::to_string(*cap) : std::string("none"),
                environments.empty() ? std::string("*") : printable(join_ids(environments)),
                removed, write_behind ? "memory,postgresql_behind" : "postgresql");
    } catch (const std::exception& e) {
      log->error("event=store_failed op=auxiliary_retention error=\"{}\"", printable(e.what()));
    }
  }

  static std::string join_ids(const std::vector<std::string>& ids) {
    std::string out;
    for (const std::string& id : ids) out += (out.empty() ? "" : ",") + id;
    return out;
  }

  // Takes the leadership of the configured environments, waiting for a leader that is
  // going away (its session ends a moment after its process) at most for
  // database.start_wait_s, at least 5 s.
  void lead(const ServiceConfig& config, LeaderLock& lock) {
    set_phase("taking the leadership");
    const auto deadline =
        std::chrono::steady_clock::now() +
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(std::max(5.0, config.database_start_wait_s)));
    while (!lock.try_acquire()) {
      if (std::chrono::steady_clock::now() >= deadline) {
        throw std::runtime_error("cannot take the leadership of the environments (" +
                                 lock.last_error() +
                                 "); another instance leads them: start this one with "
                                 "--standby (service.standby) to stand by");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    log->info("event=leading locks={} strength={}", lock.keys().size(), lock.strength());
  }

  // The HTTP endpoints first, so that /livez answers and /readyz says what the start waits
  // for; they read the engine and the stores only once `ready` is set.
  void start_metrics(const ServiceConfig& config) {
    metrics = std::make_unique<PrometheusMetrics>();
    probe = std::make_unique<PgProbe>(config.database);
    MetricsEndpoints endpoints;
    endpoints.metrics = [this] {
      if (ready.load()) metrics->update(figures());
      return metrics->exposition();
    };
    endpoints.not_ready = [this]() -> std::optional<std::string> {
      if (!ready.load()) {
        std::lock_guard<std::mutex> lock(phase_mutex);
        return "starting: " + phase;
      }
      if (auto why = probe->check()) return "database unreachable: " + *why;
      if (write_behind) {
        const WriteBehindStats w = write_behind->stats();
        if (!w.durable_up) {
          return "database unreachable: the last write failed (" + std::to_string(w.pending) +
                 " writes pending)";
        }
      }
      return std::nullopt;
    };
    server = std::make_unique<MetricsServer>(config.metrics_listen, std::move(endpoints));
    log->info("event=metrics_listening address=\"{}\" port={} endpoints=/metrics,/livez,/readyz",
              printable(config.metrics_listen), server->port());
  }

  ServiceFigures figures() const {
    ServiceFigures f;
    const EngineStats s = engine->stats();
    f.store_errors = s.store_errors;
    f.duplicates = s.duplicates;
    f.early_warnings = s.early_warnings;
    f.tasks_in_flight = engine->tasks_in_flight_by_environment();
    if (write_behind) f.store = write_behind->stats();
    if (events) {
      ReceivedSamples r = events->received();
      f.samples_received = std::move(r.by_environment);
      f.foreign_samples = r.foreign;
    }
    return f;
  }

  void set_phase(const std::string& what) {
    std::lock_guard<std::mutex> lock(phase_mutex);
    phase = what;
  }

  ~Impl() {
    // The endpoints first: no request reads what is torn down below.
    ready.store(false);
    server.reset();
    // Readers first (no new deliveries), then the dispatcher (no queued ones), then the
    // engine and the writer, and the participant last: every DDS entity is deleted
    // explicitly before the participant.
    ticker.reset();
    retention.reset();
    auxiliary_retention.reset();
    commands.reset();
    const ReceivedSamples received = events ? events->received() : ReceivedSamples{};
    events.reset();
    if (dispatcher) dispatcher->stop();
    dispatcher.reset();
    if (engine) {
      const EngineStats s = engine->stats();
      std::string samples;  // environment:count,... ("" for samples naming none)
      for (const auto& [environment, n] : received.by_environment) {
        samples += (samples.empty() ? "" : ",") + printable(environment) + ":" + std::to_string(n);
      }
      log->info("event=stopped events={} predictions={} finished={} rejected={} "
                "duplicates={} store_errors={} tasks_in_flight={} samples=\"{}\" "
                "foreign_environment_samples={}",
                s.events, s.predictions, s.finished, s.rejected, s.duplicates, s.store_errors,
                engine->tasks_in_flight(), samples, received.foreign);
    }
    engine.reset();
    takeover.reset();
    output.reset();
    participant.reset();
    if (write_behind) {
      // What PostgreSQL has not taken yet stays in the journal for the next start.
      if (!write_behind->flush(std::chrono::seconds(5))) {
        const WriteBehindStats w = write_behind->stats();
        log->warn("event=write_behind_pending entries={} journal_dir_kept=true", w.pending);
      }
    }
    store = nullptr;
    write_behind.reset();
    database.reset();
  }

  // PostgreSQL, waited for up to database.start_wait_s (retrying every second).
  std::unique_ptr<PgHistoryStore> connect(const ServiceConfig& config) {
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(config.database_start_wait_s));
    for (;;) {
      try {
        return std::make_unique<PgHistoryStore>(config.database);
      } catch (const StoreError& e) {
        if (std::chrono::steady_clock::now() >= deadline) throw;
        log->warn("event=store_unavailable op=connect retry_in_s=1 error=\"{}\"",
                  printable(e.what()));
        std::this_thread::sleep_for(std::chrono::seconds(1));
      }
    }
  }

  std::shared_ptr<spdlog::logger> log;
  std::atomic<bool> ready{false};  ///< every part below is up (set last in the constructor)
  std::mutex phase_mutex;
  std::string phase = "starting";  ///< what the start is doing, for /readyz
  /// Outlives the engine and the write-behind store, which report to it.
  std::unique_ptr<PrometheusMetrics> metrics;
  std::unique_ptr<PgProbe> probe;
  SenderLogLimit refusals{std::chrono::seconds(60)};
  std::unique_ptr<PgHistoryStore> database;
  std::unique_ptr<WriteBehindStore> write_behind;
  HistoryStore* store = nullptr;  ///< write_behind, or database when writes are synchronous
  std::unique_ptr<Ticker> retention;  ///< store.retention_days: applies it periodically
  /// store.auxiliary_retention_days / auxiliary_max_per_trip: applies them periodically.
  std::unique_ptr<Ticker> auxiliary_retention;
  std::unique_ptr<DdsParticipant> participant;
  std::unique_ptr<DdsServiceOutputWriter> output;
  /// Between the engine and `output` after a takeover: drops what the old leader published.
  std::unique_ptr<TakeoverOutput> takeover;
  std::unique_ptr<PredictionEngine> engine;
  std::unique_ptr<DdsDispatcher> dispatcher;
  std::unique_ptr<DdsAgentEventReader> events;
  std::unique_ptr<DdsCommandReader> commands;
  std::unique_ptr<Ticker> ticker;
  /// Last: destroyed first, also when the constructor throws.
  std::unique_ptr<MetricsServer> server;
};

ServiceApp::ServiceApp(const ServiceConfig& config, std::shared_ptr<spdlog::logger> logger,
                       ServiceRole role) {
  check_startable(config);
  if (!logger) logger = make_service_logger(config.log_level);
  impl_ = std::make_unique<Impl>(config, std::move(logger), std::move(role));
}

ServiceApp::~ServiceApp() = default;

PredictionEngine& ServiceApp::engine() { return *impl_->engine; }

bool ServiceApp::wait_for_output_readers(std::size_t readers,
                                         std::chrono::milliseconds timeout) const {
  return impl_->output->wait_for_readers(readers, timeout);
}

bool ServiceApp::wait_for_early_warning_readers(std::size_t readers,
                                                std::chrono::milliseconds timeout) const {
  return impl_->output->wait_for_early_warning_readers(readers, timeout);
}

namespace {

std::vector<std::string> environment_ids(const ServiceConfig& config) {
  // A shard leads the environments it owns.
  if (!config.dds.environments.empty()) return config.dds.environments;
  std::vector<std::string> ids;
  for (const Environment& env : config.environments) ids.push_back(env.id);
  return ids;
}

// Waits up to `timeout` for SIGINT or SIGTERM (blocked in every thread); true when one came.
bool stop_signal_within(const sigset_t& signals, std::chrono::milliseconds timeout, int& signal) {
  timespec wait{};
  wait.tv_sec = static_cast<time_t>(timeout.count() / 1000);
  wait.tv_nsec = static_cast<long>((timeout.count() % 1000) * 1000000);
  const int got = sigtimedwait(&signals, nullptr, &wait);
  if (got < 0) return false;  // EAGAIN (timeout) or EINTR
  signal = got;
  return true;
}

constexpr std::chrono::milliseconds kLeaderCheck{500};

}  // namespace

int run_service(const ServiceConfig& config) {
  std::shared_ptr<spdlog::logger> log = make_service_logger(config.log_level);
  // Block the stop signals before any thread exists, so that every DDS and dispatcher
  // thread inherits the mask and only sigtimedwait() below ever sees them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  int signal = 0;
  auto signal_name = [&] { return signal == SIGINT ? "SIGINT" : "SIGTERM"; };
  try {
    check_startable(config);
    LeaderLock lock(config.database, environment_ids(config));
    ServiceRole role;
    role.lock = &lock;
    if (config.standby) {
      // Stand by: discovered on DDS, reading what the leader publishes, trying the
      // leadership every 0.5 s; it is free the moment the leader's session ends.
      auto published = std::make_shared<PublishedByLeader>();
      role.participant = std::make_unique<DdsParticipant>(config.dds);
      DdsServiceOutputOptions topics;
      topics.early_warning = config.engine.early_warning.enabled;
      role.output = std::make_unique<DdsServiceOutputWriter>(*role.participant, topics);
      {
        DdsDispatcher dispatcher;
        ServiceOutputCallbacks seen;
        seen.on_prediction = [&](const PredictionMessage& m) { published->saw_prediction(m); };
        seen.on_outcome = [&](const OutcomeMessage& m) { published->saw_outcome(m.task_id); };
        seen.on_task_accepted = [&](const TaskAcceptedMessage& m) {
          published->saw_accepted(m.task_id);
        };
        // The leader publishes its environments' summaries at start (TRANSIENT_LOCAL): the
        // first one says that its outputs reach this standby.
        std::atomic<bool> following{false};
        seen.on_summary = [&](const EnvironmentSummary& s) {
          if (!following.exchange(true)) {
            log->info("event=following_leader environment={}", printable(s.environment));
          }
        };
        auto leader_output =
            std::make_unique<DdsServiceOutputReader>(*role.participant, seen, dispatcher);
        log->info("event=standby environments={} locks={}", config.environments.size(),
                  lock.keys().size());
        std::string last_reason;
        while (!lock.try_acquire()) {
          if (lock.last_error() != last_reason) {
            last_reason = lock.last_error();
            log->info("event=standing_by reason=\"{}\"", printable(last_reason));
          }
          if (stop_signal_within(stop_signals, kLeaderCheck, signal)) {
            log->info("event=stopping signal={} role=standby", signal_name());
            return 0;
          }
        }
        leader_output.reset();  // the reader first, then what it delivers to
        dispatcher.stop();
      }
      log->info("event=takeover strength={} leader_predictions_seen={} leader_outcomes_seen={}",
                lock.strength(), published->predictions(), published->outcomes());
      role.published = std::move(published);
    }
    ServiceApp app(config, log, std::move(role));
    Leadership last = Leadership::Held;
    std::uint64_t acquisitions = lock.acquisitions();
    while (!stop_signal_within(stop_signals, kLeaderCheck, signal)) {
      const Leadership now = lock.check();
      if (now == Leadership::Lost) {
        log->critical("event=leadership_lost reason=\"another instance took over while "
                      "PostgreSQL was out of reach\"");
        return 3;
      }
      if (now == Leadership::Unknown && last != Leadership::Unknown) {
        log->warn("event=leadership_unknown error=\"{}\"", printable(lock.last_error()));
      } else if (now == Leadership::Held && lock.acquisitions() != acquisitions) {
        // Its session broke (PostgreSQL restarted, or failed over) and it took the locks
        // again before any standby could.
        log->info("event=leadership_held strength={} acquisitions={}", lock.strength(),
                  lock.acquisitions());
      }
      acquisitions = lock.acquisitions();
      last = now;
    }
    log->info("event=stopping signal={}", signal_name());
  } catch (const std::exception& e) {
    log->critical("event=start_failed error=\"{}\"", e.what());
    return 1;
  }
  return 0;
}

}  // namespace punctual
