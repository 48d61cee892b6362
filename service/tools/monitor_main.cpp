// punctual-monitor: the service's messages over DDS, as a table of the tasks in flight
// refreshed in place on a terminal, or (--log, or when stdout is not a terminal, so that
// scripts keep reading lines) a line per acceptance, prediction, outcome and summary.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <csignal>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include <sys/ioctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include <punctual/core/Printable.hpp>

#include "Monitor.hpp"
#include "MonitorTable.hpp"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }
}  // namespace

// CLI11's number checks let NaN through (every comparison with it is false).
const CLI::Validator kSeconds(
    [](std::string& text) -> std::string {
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || v < 0.0) {
        return "must be a finite number of seconds >= 0, got '" + text + "'";
      }
      return std::string();
    },
    "SECONDS");

int main(int argc, char** argv) {
  CLI::App app{"punctual-monitor: the service's predictions, outcomes and summaries as they arrive"};
  punctual::DdsConfig dds;
  dds.name = "punctual-monitor";
  double duration_s = 0.0;
  std::size_t until_outcomes = 0;
  bool quiet_summaries = false;
  app.add_option("--domain", dds.domain_id, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--qos-profiles", dds.profiles_file,
                 "Fast DDS QoS profiles XML file (default: the installed punctual_profiles.xml)");
  app.add_option("--participant-profile", dds.participant_profile, "participant profile")
      ->capture_default_str();
  app.add_option("--partition", dds.partition, "DDS partition")->capture_default_str();
  std::string environments, discovery;
  app.add_option("--environments", environments,
                 "environments to show, comma-separated, each in <partition>/env/<id>; '*': every "
                 "environment and the unsharded traffic; default: the unsharded traffic only");
  app.add_option("--discovery", discovery,
                 "Fast DDS discovery servers, comma-separated udp://IPv4:PORT or "
                 "udp://[IPv6]:PORT; default: "
                 "multicast discovery");
  app.add_option("--duration", duration_s, "stop after this many seconds (0: until SIGINT)")
      ->check(kSeconds)
      ->capture_default_str();
  app.add_option("--until-outcomes", until_outcomes, "stop after this many outcomes (0: never)")
      ->capture_default_str();
  app.add_flag("--no-summaries", quiet_summaries, "do not print summaries");
  bool log_mode = false;
  bool table_mode = false;
  double refresh_s = 1.0;
  auto* o_log = app.add_flag("--log", log_mode,
                             "a line per message (the default when stdout is not a terminal)");
  app.add_flag("--table", table_mode,
               "the table of tasks in flight even when stdout is not a terminal (printed "
               "plainly at each refresh)")
      ->excludes(o_log);
  app.add_option("--refresh", refresh_s, "table: seconds between redraws")
      ->check(kSeconds)
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  std::string security_dir;
  std::string security_identity = "dashboard";
  app.add_option("--security-dir", security_dir, "DDS Security: a deploy/security/make-pki.sh directory");
  app.add_option("--security-identity", security_identity, "DDS Security: this participant's name in it")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  dds.environments = punctual::split_list(environments);
  dds.discovery = punctual::split_list(discovery);
  if (!security_dir.empty()) dds.security = punctual::security_from_directory(security_dir, security_identity);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    punctual::validate_config(dds);
    const bool tty = ::isatty(STDOUT_FILENO) == 1;
    const bool table = table_mode || (tty && !log_mode);
    // In table mode the lines go nowhere; the printer still counts for the last line.
    std::ostringstream discarded;
    punctual::MonitorPrinter printer(table ? static_cast<std::ostream&>(discarded) : std::cout);
    std::mutex table_mutex;
    punctual::TaskTable tasks;
    bool dirty = true;
    auto to_table = [&](auto&& apply) {
      if (!table) return;
      std::lock_guard<std::mutex> lock(table_mutex);
      apply();
      dirty = true;
      discarded.str("");
    };
    punctual::DdsParticipant participant(dds);
    punctual::DdsDispatcher dispatcher;
    punctual::ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = [&](const punctual::PredictionMessage& m) {
      printer.on_prediction(m);
      to_table([&] { tasks.on_prediction(m); });
    };
    callbacks.on_outcome = [&](const punctual::OutcomeMessage& m) {
      printer.on_outcome(m);
      to_table([&] { tasks.on_outcome(m); });
      if (until_outcomes > 0 && printer.outcomes() >= until_outcomes) g_stop = true;
    };
    callbacks.on_early_warning = [&](const punctual::EarlyWarningMessage& m) {
      printer.on_early_warning(m);
      to_table([&] { tasks.on_early_warning(m); });
    };
    callbacks.on_task_accepted = [&](const punctual::TaskAcceptedMessage& m) {
      printer.on_task_accepted(m);
      to_table([&] { tasks.on_task_accepted(m); });
    };
    if (!quiet_summaries) {
      callbacks.on_summary = [&](const punctual::EnvironmentSummary& s) {
        printer.on_summary(s);
        to_table([&] { tasks.on_summary(s); });
      };
    }
    // The table: redrawn in place on a terminal (ANSI home and clear), else printed whole
    // after a separator line whenever it changed.
    auto draw = [&] {
      std::lock_guard<std::mutex> lock(table_mutex);
      if (!dirty) return;
      dirty = false;
      std::size_t rows = 20;
      winsize ws{};
      if (tty && ::ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_row > 0) {
        rows = ws.ws_row > 16 ? static_cast<std::size_t>(ws.ws_row) - 14 : 2;
      }
      std::ostringstream frame;
      tasks.render(frame, rows);
      if (tty) {
        std::cout << "\x1b[H\x1b[2J" << frame.str() << std::flush;
      } else {
        std::cout << "----\n" << frame.str() << std::flush;
      }
    };
    std::cerr << "punctual-monitor: listening on DDS domain " << dds.domain_id << ", partition '"
              << dds.partition << "'\n";
    punctual::DdsServiceOutputReader reader(participant, callbacks, dispatcher,
                                            [](const std::string& why) {
                                              std::cerr << "punctual-monitor: rejected sample: "
                                                        << punctual::printable(why) << '\n';
                                            });
    const auto start = std::chrono::steady_clock::now();
    auto next_draw = start;
    while (!g_stop) {
      if (table && std::chrono::steady_clock::now() >= next_draw) {
        draw();
        next_draw += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(refresh_s));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (duration_s > 0.0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= duration_s) break;
    }
    dispatcher.stop();
    if (table) draw();
    std::cout << "monitor: " << printer.correct() << " of " << printer.judged()
              << " judged predictions right, " << printer.outcomes() << " outcomes\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "punctual-monitor: " << e.what() << '\n';
    return 1;
  }
}
