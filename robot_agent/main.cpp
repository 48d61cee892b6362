// punctual-agent: connects a robot stack to the prediction service. Reads the agent
// stream (JSON Lines, robot_agent/README.md) from stdin or a UNIX socket, publishes the
// task events over DDS, and logs the service's acknowledgement (TaskAccepted) of each task.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <punctual/agent/StreamProtocol.hpp>
#include <punctual/agent/TaskAcceptance.hpp>
#include <punctual/agent/TaskAgent.hpp>
#include <punctual/core/Printable.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include "app/AgentRunner.hpp"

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

// Not CLI::PositiveNumber: its message prints the largest double in full (309 digits).
const CLI::Validator kPositiveSeconds(
    [](std::string& text) -> std::string {
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || v <= 0.0) {
        return "must be a finite number of seconds > 0, got '" + text + "'";
      }
      return std::string();
    },
    "SECONDS");

int main(int argc, char** argv) {
  CLI::App cli{"punctual-agent: turns a robot's task stream (JSON Lines) into Punctual events"};
  std::string robot_id;
  punctual::AgentInput input;
  punctual::DdsConfig dds;
  dds.name = "punctual-agent";
  double wait_s = 10.0;
  double ack_timeout_s = 10.0;
  double back_pressure_s = 30.0;
  cli.add_option("--robot-id", robot_id, "this robot's id")->required();
  cli.add_option("--socket", input.socket_path, "listen on this UNIX socket instead of stdin");
  cli.add_option("--domain", dds.domain_id, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  cli.add_option("--qos-profiles", dds.profiles_file,
                 "Fast DDS QoS profiles XML file (default: the installed punctual_profiles.xml)");
  cli.add_option("--participant-profile", dds.participant_profile, "participant profile")
      ->capture_default_str();
  cli.add_option("--partition", dds.partition, "DDS partition")->capture_default_str();
  std::string environment, discovery;
  cli.add_option("--environment,--environments", environment,
                 "this robot's environment: its events go to <partition>/env/<id>/robot/<robot "
                 "id> (the service instance owning that environment reads them); default: the "
                 "unsharded <partition>/robot/<robot id>");
  cli.add_option("--discovery", discovery,
                 "Fast DDS discovery servers, comma-separated udp://IPv4:PORT or "
                 "udp://[IPv6]:PORT; default: "
                 "multicast discovery");
  cli.add_option("--wait-for-service", wait_s,
                 "seconds to wait for the service's readers before reading input")
      ->check(kSeconds)
      ->capture_default_str();
  cli.add_option("--ack-timeout,--linger", ack_timeout_s,
                 "at exit, longest wait in seconds for the service to acknowledge every event")
      ->check(kSeconds)
      ->capture_default_str();
  cli.add_option("--back-pressure-limit", back_pressure_s,
                 "longest wait in seconds for room to publish one event while the service has "
                 "not acknowledged earlier ones; then the event is reported undelivered")
      ->check(kPositiveSeconds)
      ->capture_default_str();
  std::string security_dir, security_identity;
  cli.add_option("--security-dir", security_dir, "DDS Security: a deploy/security/make-pki.sh directory");
  cli.add_option("--security-identity", security_identity,
                 "DDS Security: this agent's name in it (e.g. agent-1); required with --security-dir");
  CLI11_PARSE(cli, argc, argv);
  dds.environments = punctual::split_list(environment);
  dds.discovery = punctual::split_list(discovery);
  if (!security_dir.empty()) {
    if (security_identity.empty()) {
      std::fprintf(stderr, "punctual-agent: --security-identity: required with --security-dir\n");
      return 2;
    }
    dds.security = punctual::security_from_directory(security_dir, security_identity);
  }

  try {
    // Before any DDS thread exists, so that they inherit the blocked stop signals.
    punctual::block_stop_signals();
    punctual::DdsParticipant participant(dds);
    punctual::AgentWriterOptions writer_options;
    writer_options.back_pressure_limit =
        std::chrono::milliseconds(static_cast<long>(back_pressure_s * 1000));
    // The robot's own partition: a DDS Security grant binds it to this agent's identity.
    writer_options.robot_id = robot_id;
    writer_options.on_back_pressure = [](const std::string& topic, std::chrono::milliseconds w) {
      std::fprintf(stderr,
                   "punctual-agent: back-pressure on %s: the service has not acknowledged "
                   "earlier events; waiting (%.1f s so far)\n",
                   topic.c_str(), static_cast<double>(w.count()) / 1000.0);
    };
    punctual::DdsAgentEventWriter writer(participant, writer_options);
    punctual::AcceptanceWatch watch(robot_id, writer);
    punctual::DdsDispatcher dispatcher;
    punctual::ServiceOutputCallbacks acknowledgements;
    acknowledgements.on_task_accepted = [&watch](const punctual::TaskAcceptedMessage& m) {
      if (const auto line = watch.on_task_accepted(m)) {
        // describe_acceptance() escapes the task id.
        std::fprintf(stderr, "punctual-agent: %s\n", line->c_str());
      }
    };
    punctual::DdsServiceOutputReader reader(
        participant, acknowledgements, dispatcher, [](const std::string& why) {
          std::fprintf(stderr, "punctual-agent: rejected acknowledgement: %s\n",
                       punctual::printable(why).c_str());
        });
    if (!writer.wait_for_readers(1, std::chrono::milliseconds(static_cast<long>(wait_s * 1000)))) {
      std::fprintf(stderr, "punctual-agent: no service matched within %.1f s; going on\n", wait_s);
    }
    std::fprintf(stderr,
                 "punctual-agent: ready robot=%s input=%s domain=%d partition='%s' "
                 "environment='%s'\n",
                 punctual::printable(robot_id).c_str(),
                 input.socket_path.empty() ? "stdin"
                                           : punctual::printable(input.socket_path).c_str(),
                 dds.domain_id, punctual::printable(dds.partition).c_str(),
                 punctual::printable(environment).c_str());
    punctual::TaskAgent agent(robot_id, watch);
    punctual::StreamAgent stream(agent, [](const std::string& message) {
      std::fprintf(stderr, "punctual-agent: %s\n", punctual::printable(message).c_str());
    });
    const punctual::InputEnd end = punctual::run_agent_input(input, stream);
    if (agent.in_flight()) {
      // Stopping with a task in flight: end it explicitly rather than leave it open.
      const std::string task = agent.account().task_id;
      try {
        agent.abandon();
        std::fprintf(stderr, "punctual-agent: abandoned task=%s reason=%s\n",
                     punctual::printable(task).c_str(),
                     end == punctual::InputEnd::EndOfInput ? "end_of_input" : "stopped");
      } catch (const std::exception& e) {
        std::fprintf(stderr, "punctual-agent: could not abandon task=%s: %s\n",
                     punctual::printable(task).c_str(), punctual::printable(e.what()).c_str());
      }
    }
    const std::vector<std::string> unacknowledged = writer.unacknowledged(
        std::chrono::milliseconds(static_cast<long>(std::max(0.0, ack_timeout_s) * 1000)));
    const punctual::StreamStats s = stream.stats();
    dispatcher.stop();  // no acknowledgement is counted after the summary
    const punctual::AgentDelivery d = writer.delivery();
    std::string pending;
    for (const std::string& topic : unacknowledged) pending += (pending.empty() ? "" : ",") + topic;
    std::fprintf(stderr,
                 "punctual-agent: done lines=%zu applied=%zu errors=%zu state=%s tasks=%zu "
                 "accepted=%zu events=%zu undelivered=%zu back_pressure=%zu unacknowledged=%s\n",
                 s.lines, s.applied, s.errors, punctual::to_string(agent.state()), watch.started(),
                 watch.accepted(), d.written, d.undelivered, d.retries,
                 pending.empty() ? "none" : pending.c_str());
    if (d.undelivered > 0 || !unacknowledged.empty()) {
      std::fprintf(stderr,
                   "punctual-agent: not every event reached the service (undelivered=%zu, "
                   "unacknowledged on: %s)\n",
                   d.undelivered, pending.empty() ? "none" : pending.c_str());
      return 3;
    }
    if (s.errors > 0) {
      std::fprintf(stderr, "punctual-agent: %zu of %zu input lines were rejected (reasons above)\n",
                   s.errors, s.lines);
      return 4;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-agent: %s\n", punctual::printable(e.what()).c_str());
    return 1;
  }
  return 0;
}
