// punctual-agent: connects a robot stack to the prediction service. Reads the agent
// stream (JSON Lines, robot_agent/README.md) from stdin or a UNIX socket, publishes the
// task events over DDS, and logs the service's acknowledgement (TaskAccepted) of each task.
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include <punctual/agent/StreamProtocol.hpp>
#include <punctual/agent/TaskAcceptance.hpp>
#include <punctual/agent/TaskAgent.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

#include "app/AgentRunner.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"punctual-agent: turns a robot's task stream (JSON Lines) into Punctual events"};
  std::string robot_id;
  punctual::AgentInput input;
  punctual::DdsConfig dds;
  dds.name = "punctual-agent";
  double wait_s = 10.0;
  double linger_s = 1.0;
  cli.add_option("--robot-id", robot_id, "this robot's id")->required();
  cli.add_option("--socket", input.socket_path, "listen on this UNIX socket instead of stdin");
  cli.add_option("--domain", dds.domain_id, "DDS domain id (0..232)");
  cli.add_option("--qos-profiles", dds.profiles_file, "Fast DDS QoS profiles XML file");
  cli.add_option("--participant-profile", dds.participant_profile, "participant profile");
  cli.add_option("--partition", dds.partition, "DDS partition");
  cli.add_option("--wait-for-service", wait_s,
                 "seconds to wait for the service's readers before reading input");
  cli.add_option("--linger", linger_s,
                 "seconds to stay after the end of stdin, so reliable samples are delivered");
  std::string security_dir, security_identity;
  cli.add_option("--security-dir", security_dir, "DDS Security: a deploy/security/make-pki.sh directory");
  cli.add_option("--security-identity", security_identity,
                 "DDS Security: this agent's name in it (e.g. agent-1); required with --security-dir");
  CLI11_PARSE(cli, argc, argv);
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
    punctual::DdsAgentEventWriter writer(participant);
    punctual::AcceptanceWatch watch(robot_id, writer);
    punctual::DdsDispatcher dispatcher;
    punctual::ServiceOutputCallbacks acknowledgements;
    acknowledgements.on_task_accepted = [&watch](const punctual::TaskAcceptedMessage& m) {
      if (const auto line = watch.on_task_accepted(m)) {
        std::fprintf(stderr, "punctual-agent: %s\n", line->c_str());
      }
    };
    punctual::DdsServiceOutputReader reader(
        participant, acknowledgements, dispatcher, [](const std::string& why) {
          std::fprintf(stderr, "punctual-agent: rejected acknowledgement: %s\n", why.c_str());
        });
    if (!writer.wait_for_readers(1, std::chrono::milliseconds(static_cast<long>(wait_s * 1000)))) {
      std::fprintf(stderr, "punctual-agent: no service matched within %.1f s; going on\n", wait_s);
    }
    std::fprintf(stderr, "punctual-agent: ready robot=%s input=%s\n", robot_id.c_str(),
                 input.socket_path.empty() ? "stdin" : input.socket_path.c_str());
    punctual::TaskAgent agent(robot_id, watch);
    punctual::StreamAgent stream(agent, [](const std::string& message) {
      std::fprintf(stderr, "punctual-agent: %s\n", message.c_str());
    });
    punctual::run_agent_input(input, stream);
    const punctual::StreamStats s = stream.stats();
    if (input.socket_path.empty() && linger_s > 0.0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<long>(linger_s * 1000)));
    }
    dispatcher.stop();  // no acknowledgement is counted after the summary
    std::fprintf(stderr,
                 "punctual-agent: done lines=%zu applied=%zu errors=%zu state=%s tasks=%zu "
                 "accepted=%zu\n",
                 s.lines, s.applied, s.errors, punctual::to_string(agent.state()), watch.started(),
                 watch.accepted());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "punctual-agent: %s\n", e.what());
    return 1;
  }
  return 0;
}
