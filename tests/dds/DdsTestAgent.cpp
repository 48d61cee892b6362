// A robot agent reduced to its DDS writer, for the liveliness tests: it publishes one
// TaskStarted for the robot id it is given, prints "started" and waits. SIGKILL is a crash;
// SIGTERM is a clean shutdown (destructors run, the participant leaves the domain).
// Usage: punctual-dds-test-agent <domain> <partition> <robot_id> <profiles_file>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <unistd.h>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/Names.hpp>

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_term(int /*signal*/) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s <domain> <partition> <robot_id> <profiles_file>\n", argv[0]);
    return 2;
  }
  std::signal(SIGTERM, on_term);
  try {
    punctual::DdsConfig config;
    config.domain_id = std::atoi(argv[1]);
    config.partition = argv[2];
    config.profiles_file = argv[4];
    config.participant_profile = punctual::dds::kProfileParticipantLocal;
    config.name = "punctual_test_agent";
    punctual::DdsParticipant participant(config);
    punctual::DdsAgentEventWriter writer(participant);
    if (!writer.wait_for_readers(1, std::chrono::seconds(10))) {
      std::fprintf(stderr, "no reader matched\n");
      return 1;
    }
    punctual::TaskStarted started;
    started.robot_id = argv[3];
    started.task_id = std::string("task-of-") + argv[3];
    started.route.environment = "warehouse-a";
    started.deadline_s = 100.0;
    writer.on_task_started(started);
    std::printf("started\n");
    std::fflush(stdout);
    while (g_stop == 0) ::pause();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "test agent: %s\n", e.what());
    return 1;
  }
}
