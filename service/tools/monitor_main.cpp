// punctual-monitor: prints the service's task acceptances, predictions, outcomes and summaries
// over DDS.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <csignal>
#include <iostream>
#include <mutex>
#include <thread>

#include <CLI/CLI.hpp>

#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include <punctual/core/Printable.hpp>

#include "Monitor.hpp"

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
  app.add_option("--duration", duration_s, "stop after this many seconds (0: until SIGINT)")
      ->check(kSeconds)
      ->capture_default_str();
  app.add_option("--until-outcomes", until_outcomes, "stop after this many outcomes (0: never)")
      ->capture_default_str();
  app.add_flag("--no-summaries", quiet_summaries, "do not print summaries");
  std::string security_dir;
  std::string security_identity = "dashboard";
  app.add_option("--security-dir", security_dir, "DDS Security: a deploy/security/make-pki.sh directory");
  app.add_option("--security-identity", security_identity, "DDS Security: this participant's name in it")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!security_dir.empty()) dds.security = punctual::security_from_directory(security_dir, security_identity);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    punctual::validate_config(dds);
    punctual::MonitorPrinter printer(std::cout);
    punctual::DdsParticipant participant(dds);
    punctual::DdsDispatcher dispatcher;
    punctual::ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = [&](const punctual::PredictionMessage& m) { printer.on_prediction(m); };
    callbacks.on_outcome = [&](const punctual::OutcomeMessage& m) {
      printer.on_outcome(m);
      if (until_outcomes > 0 && printer.outcomes() >= until_outcomes) g_stop = true;
    };
    callbacks.on_early_warning = [&](const punctual::EarlyWarningMessage& m) {
      printer.on_early_warning(m);
    };
    callbacks.on_task_accepted = [&](const punctual::TaskAcceptedMessage& m) {
      printer.on_task_accepted(m);
    };
    if (!quiet_summaries) {
      callbacks.on_summary = [&](const punctual::EnvironmentSummary& s) { printer.on_summary(s); };
    }
    std::cerr << "punctual-monitor: listening on DDS domain " << dds.domain_id << ", partition '"
              << dds.partition << "'\n";
    punctual::DdsServiceOutputReader reader(participant, callbacks, dispatcher,
                                            [](const std::string& why) {
                                              std::cerr << "punctual-monitor: rejected sample: "
                                                        << punctual::printable(why) << '\n';
                                            });
    const auto start = std::chrono::steady_clock::now();
    while (!g_stop) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (duration_s > 0.0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >= duration_s) break;
    }
    dispatcher.stop();
    std::cout << "monitor: " << printer.correct() << " of " << printer.judged()
              << " judged predictions right, " << printer.outcomes() << " outcomes\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "punctual-monitor: " << e.what() << '\n';
    return 1;
  }
}
