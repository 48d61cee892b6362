// DDS Security over real Fast DDS participants: a PKI made by deploy/security/make-pki.sh
// at test time (a temporary directory per test process), the secure pair works, outsiders
// (no credentials, or another PKI's) get nothing, the permissions refuse what the design
// forbids, and secure processes exit cleanly.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsCommands.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>
#include <punctual/dds/Names.hpp>

#include "Equality.hpp"
#include "Samples.hpp"
#include "PartitionWriter.hpp"
#include "TestSupport.hpp"

namespace punctual {
namespace {

using namespace punctual::test;
using std::chrono::milliseconds;

constexpr milliseconds kMatch{10000};
constexpr milliseconds kDeliver{10000};
// How long an outsider is given to receive something it must not: several discovery
// rounds and heartbeats (100 ms) of the secure writer.
constexpr milliseconds kQuiet{1500};

// A PKI made by make-pki.sh in a fresh temporary directory, removed on destruction.
class TestPki {
 public:
  explicit TestPki(const std::string& options = "--agents 2") {
    std::string tmpl = (std::filesystem::temp_directory_path() / "punctual-pki-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = tmpl;
    const std::string log = dir_ + ".log";
    const std::string command = std::string("bash '") + PUNCTUAL_MAKE_PKI + "' '" + dir_ + "' " +
                                options + " >'" + log + "' 2>&1";
    const int rc = std::system(command.c_str());
    std::ifstream in(log);
    const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::filesystem::remove(log);
    if (rc != 0) throw std::runtime_error("make-pki.sh failed: " + output);
  }
  ~TestPki() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  TestPki(const TestPki&) = delete;
  TestPki& operator=(const TestPki&) = delete;

  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
};

// One PKI per test process (ctest runs each test in its own process).
const TestPki& pki() {
  static TestPki shared;
  return shared;
}

DdsConfig secure_config(const std::string& partition, const std::string& identity,
                        const TestPki& from = pki()) {
  DdsConfig config = local_config(partition, "punctual_test_" + identity);
  config.security = security_from_directory(from.dir(), identity);
  return config;
}

// Predictions delivered to a reader on `participant`.
struct PredictionListener {
  explicit PredictionListener(DdsParticipant& participant)
      : reader(participant, callbacks_for(collector), dispatcher) {}
  ~PredictionListener() { dispatcher.stop(); }

  static ServiceOutputCallbacks callbacks_for(Collector<PredictionMessage>& c) {
    ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = c.sink();
    return callbacks;
  }

  Collector<PredictionMessage> collector;
  DdsDispatcher dispatcher;
  DdsServiceOutputReader reader;
};

bool has_robot(const std::vector<PredictionMessage>& v, const std::string& robot) {
  for (const PredictionMessage& m : v) {
    if (m.robot_id == robot) return true;
  }
  return false;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Security, SecureServiceAndDashboardExchangeAPrediction) {
  const std::string partition = unique_partition();
  DdsParticipant service(secure_config(partition, "service"));
  DdsParticipant dashboard(secure_config(partition, "dashboard"));
  DdsServiceOutputWriter writer(service);
  PredictionListener listener(dashboard);
  ASSERT_TRUE(writer.wait_for_prediction_readers(1, kMatch));

  writer.publish_prediction(sample_prediction());
  ASSERT_TRUE(listener.collector.wait_count(1, kDeliver));
  expect_eq(sample_prediction(), listener.collector.values().at(0));
  EXPECT_TRUE(writer.wait_for_acknowledgments(kDeliver));
}

TEST(Security, AgentEventsReachTheSecureService) {
  const std::string partition = unique_partition();
  DdsParticipant agent(secure_config(partition, "agent-1"));
  DdsParticipant service(secure_config(partition, "service"));
  Collector<GoalReached> goals;
  class GoalSink : public AgentEventSink {
   public:
    explicit GoalSink(Collector<GoalReached>& c) : c_(c) {}
    void on_task_started(const TaskStarted&) override {}
    void on_progress(const TaskProgress&) override {}
    void on_goal_reached(const GoalReached& e) override { c_.add(e); }
    void on_task_finished(const TaskFinished&) override {}

   private:
    Collector<GoalReached>& c_;
  } sink(goals);
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(service, sink, dispatcher);
  AgentWriterOptions options;
  options.robot_id = "robot-1";  // agent-1's robot (make-pki.sh)
  DdsAgentEventWriter writer(agent, options);
  ASSERT_TRUE(writer.wait_for_readers(1, kMatch));
  writer.on_goal_reached(sample_goal("robot-1"));
  ASSERT_TRUE(goals.wait_count(1, kDeliver));
  expect_eq(sample_goal("robot-1"), goals.values().at(0));
  dispatcher.stop();
}

// A dashboard's identity covers every robot's partition: it reads the progress of two agents,
// each bound to its own robot.
TEST(Security, TheDashboardIdentityReadsTheProgressOfEveryRobot) {
  const std::string partition = unique_partition();
  DdsParticipant dashboard(secure_config(partition, "dashboard"));
  Collector<TaskProgress> progress;
  DdsDispatcher dispatcher;
  DdsProgressReader reader(dashboard, progress.sink(), dispatcher);
  std::vector<std::unique_ptr<DdsParticipant>> agents;
  std::vector<std::unique_ptr<DdsAgentEventWriter>> writers;
  for (const int n : {1, 2}) {
    agents.push_back(std::make_unique<DdsParticipant>(
        secure_config(partition, "agent-" + std::to_string(n))));
    AgentWriterOptions options;
    options.robot_id = "robot-" + std::to_string(n);  // agent-n's robot (make-pki.sh)
    writers.push_back(std::make_unique<DdsAgentEventWriter>(*agents.back(), options));
  }
  ASSERT_TRUE(reader.wait_for_writers(2, kMatch));
  auto robots_seen = [&] {
    std::set<std::string> robots;
    for (const TaskProgress& p : progress.values()) robots.insert(p.robot_id);
    return robots;
  };
  // Best effort: keep publishing until both robots' progress has arrived (bounded).
  const auto deadline = std::chrono::steady_clock::now() + kDeliver;
  while (robots_seen().size() < 2 && std::chrono::steady_clock::now() < deadline) {
    for (std::size_t i = 0; i < writers.size(); ++i) {
      TaskProgress p = sample_progress();
      p.robot_id = "robot-" + std::to_string(i + 1);
      writers[i]->on_progress(p);
    }
    progress.wait_count(progress.values().size() + 1, milliseconds(50));
  }
  EXPECT_EQ(robots_seen(), (std::set<std::string>{"robot-1", "robot-2"}));
  dispatcher.stop();
}

TEST(Security, AnAgentIdentityPublishesOnlyInItsOwnRobotsPartition) {
  const std::string partition = unique_partition();
  DdsParticipant agent(secure_config(partition, "agent-1"));
  AgentWriterOptions options;
  options.robot_id = "robot-2";  // agent-2's robot
  try {
    DdsAgentEventWriter writer(agent, options);
    FAIL() << "agent-1 created writers in robot-2's partition";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(robot_partition(partition, "robot-2")),
              std::string::npos)
        << e.what();
  }
  // Nor in the common partition, where a writer may speak for any robot.
  EXPECT_THROW(DdsAgentEventWriter common(agent), std::runtime_error);
  PartitionGoalWriter raw_common(agent, partition);
  EXPECT_FALSE(raw_common.ok());
  options.robot_id = "robot-1";
  EXPECT_NO_THROW(DdsAgentEventWriter own(agent, options));
}

TEST(Security, TheServiceRefusesAnotherRobotsEventsFromAnAgentIdentity) {
  // A hacked agent-1: in robot-1's partition (all its grant allows), claiming robot-2.
  const std::string partition = unique_partition();
  DdsParticipant service(secure_config(partition, "service"));
  DdsParticipant agent(secure_config(partition, "agent-1"));
  class GoalSink : public AgentEventSink {
   public:
    void on_task_started(const TaskStarted&) override {}
    void on_progress(const TaskProgress&) override {}
    void on_goal_reached(const GoalReached& e) override { goals.add(e); }
    void on_task_finished(const TaskFinished&) override {}
    Collector<GoalReached> goals;
  } sink;
  Collector<std::string> rejected;
  DdsDispatcher dispatcher;
  DdsAgentEventReader reader(service, sink, dispatcher, {}, rejected.sink());
  PartitionGoalWriter hacked(agent, robot_partition(partition, "robot-1"));
  ASSERT_TRUE(hacked.ok());
  ASSERT_TRUE(hacked.wait_matched(kMatch));
  ASSERT_TRUE(hacked.write(sample_goal("robot-2")));
  ASSERT_TRUE(hacked.write(sample_goal("robot-1")));
  ASSERT_TRUE(sink.goals.wait_count(1, kDeliver));
  ASSERT_TRUE(rejected.wait_count(1, kDeliver));
  EXPECT_EQ(sink.goals.values().size(), 1u);
  EXPECT_EQ(sink.goals.values().at(0).robot_id, "robot-1");
  EXPECT_NE(rejected.values().at(0).find("'robot-2' from the writer of robot 'robot-1'"),
            std::string::npos)
      << rejected.values().at(0);
  dispatcher.stop();
}

TEST(Security, SecureAgentReceivesTheAcknowledgementOfItsTask) {
  const std::string partition = unique_partition();
  DdsParticipant service(secure_config(partition, "service"));
  DdsParticipant agent(secure_config(partition, "agent-1"));
  DdsServiceOutputWriter writer(service);
  Collector<TaskAcceptedMessage> accepted;
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks callbacks;
  callbacks.on_task_accepted = accepted.sink();
  DdsServiceOutputReader reader(agent, callbacks, dispatcher);
  ASSERT_TRUE(writer.wait_for_task_accepted_readers(1, kMatch));
  writer.publish_task_accepted(sample_task_accepted_unknown_route("robot-1"));
  ASSERT_TRUE(accepted.wait_count(1, kDeliver));
  expect_eq(sample_task_accepted_unknown_route("robot-1"), accepted.values().at(0));
  dispatcher.stop();
}

TEST(Security, ParticipantWithoutCredentialsGetsNothingAndSendsNothing) {
  const std::string partition = unique_partition();
  DdsParticipant service(secure_config(partition, "service"));
  DdsParticipant dashboard(secure_config(partition, "dashboard"));
  DdsParticipant plain(local_config(partition, "punctual_test_plain"));  // security off
  DdsServiceOutputWriter secure_writer(service);
  DdsServiceOutputWriter plain_writer(plain);
  PredictionListener secure_listener(dashboard);
  PredictionListener plain_listener(plain);
  ASSERT_TRUE(secure_writer.wait_for_prediction_readers(1, kMatch));

  secure_writer.publish_prediction(sample_prediction("robot-secure", 1.0));
  plain_writer.publish_prediction(sample_prediction("robot-plain", 2.0));
  ASSERT_TRUE(secure_listener.collector.wait(
      [](const std::vector<PredictionMessage>& v) { return has_robot(v, "robot-secure"); },
      kDeliver));

  // The outsider neither receives the secure sample nor gets its own one in.
  EXPECT_FALSE(plain_listener.collector.wait(
      [](const std::vector<PredictionMessage>& v) { return has_robot(v, "robot-secure"); },
      kQuiet));
  EXPECT_FALSE(has_robot(secure_listener.collector.values(), "robot-plain"));
  EXPECT_FALSE(plain_writer.wait_for_prediction_readers(2, milliseconds(0)))
      << "the plain writer matched the secure reader";
  EXPECT_FALSE(secure_writer.wait_for_prediction_readers(2, milliseconds(0)))
      << "the secure writer matched the plain reader";
  // The plain participant still talks to itself: it is shut out, not broken.
  EXPECT_TRUE(plain_listener.collector.wait(
      [](const std::vector<PredictionMessage>& v) { return has_robot(v, "robot-plain"); },
      kDeliver));

  // And the secure pair goes on working next to it.
  secure_writer.publish_prediction(sample_prediction("robot-secure-2", 3.0));
  EXPECT_TRUE(secure_listener.collector.wait(
      [](const std::vector<PredictionMessage>& v) { return has_robot(v, "robot-secure-2"); },
      kDeliver));
}

TEST(Security, ParticipantOfAnotherPkiGetsNothing) {
  const std::string partition = unique_partition();
  TestPki other("--agents 0");
  DdsParticipant service(secure_config(partition, "service"));
  DdsParticipant dashboard(secure_config(partition, "dashboard"));
  DdsParticipant stranger(secure_config(partition, "dashboard", other));
  DdsServiceOutputWriter writer(service);
  PredictionListener listener(dashboard);
  PredictionListener stranger_listener(stranger);
  ASSERT_TRUE(writer.wait_for_prediction_readers(1, kMatch));
  writer.publish_prediction(sample_prediction("robot-secure", 1.0));
  ASSERT_TRUE(listener.collector.wait_count(1, kDeliver));
  EXPECT_FALSE(stranger_listener.collector.wait_count(1, kQuiet));
  EXPECT_FALSE(writer.wait_for_prediction_readers(2, milliseconds(0)));
}

// Fast DDS 2.9.1 checks the local permissions when an endpoint is created: the DataWriter
// (or DataReader) is not created at all, so our adapters throw, naming the topic.
TEST(Security, DashboardMayNotPublishPredictions) {
  const std::string partition = unique_partition();
  DdsParticipant dashboard(secure_config(partition, "dashboard"));
  const std::string error = error_of([&] { DdsServiceOutputWriter writer(dashboard); });
  EXPECT_NE(error.find("could not create a writer on 'punctual_prediction'"), std::string::npos)
      << error;
  EXPECT_NE(error.find("permissions of 'dashboard'"), std::string::npos) << error;
  // Reading the service's output is what a dashboard may do.
  EXPECT_NO_THROW(PredictionListener listener(dashboard));
}

TEST(Security, EveryRoleIsHeldToItsGrant) {
  const std::string partition = unique_partition();
  DdsParticipant agent(secure_config(partition, "agent-2"));
  DdsParticipant service(secure_config(partition, "service"));
  DdsParticipant fleet(secure_config(partition, "fleet-manager"));
  DdsParticipant dashboard(secure_config(partition, "dashboard"));
  DdsDispatcher dispatcher;
  ServiceOutputCallbacks predictions;
  predictions.on_prediction = [](const PredictionMessage&) {};
  ServiceOutputCallbacks acceptances;
  acceptances.on_task_accepted = [](const TaskAcceptedMessage&) {};
  CommandCallbacks commands;
  commands.on_auxiliary = [](const AuxiliaryCommand&) {};
  class NullSink : public AgentEventSink {
    void on_task_started(const TaskStarted&) override {}
    void on_progress(const TaskProgress&) override {}
    void on_goal_reached(const GoalReached&) override {}
    void on_task_finished(const TaskFinished&) override {}
  } sink;

  // Agents publish their robot's events and read only the acknowledgement of their tasks.
  AgentWriterOptions own_robot;
  own_robot.robot_id = "robot-2";
  EXPECT_NO_THROW(DdsAgentEventWriter w(agent, own_robot));
  EXPECT_NO_THROW(DdsServiceOutputReader r(agent, acceptances, dispatcher));
  EXPECT_THROW(DdsServiceOutputReader r(agent, predictions, dispatcher), std::runtime_error);
  EXPECT_THROW(DdsCommandWriter w(agent), std::runtime_error);
  EXPECT_THROW(DdsServiceOutputWriter w(agent), std::runtime_error);
  // The service reads events and commands and publishes its output, not events.
  EXPECT_NO_THROW(DdsAgentEventReader r(service, sink, dispatcher));
  EXPECT_NO_THROW(DdsCommandReader r(service, commands, dispatcher));
  EXPECT_NO_THROW(DdsServiceOutputWriter w(service));
  EXPECT_THROW(DdsAgentEventWriter w(service), std::runtime_error);
  EXPECT_THROW(DdsCommandWriter w(service), std::runtime_error);
  // The fleet manager sends commands and reads the output, but does not pose as the service.
  EXPECT_NO_THROW(DdsCommandWriter w(fleet));
  EXPECT_NO_THROW(DdsServiceOutputReader r(fleet, predictions, dispatcher));
  EXPECT_NO_THROW(DdsServiceOutputReader r(fleet, acceptances, dispatcher));
  EXPECT_THROW(DdsServiceOutputWriter w(fleet), std::runtime_error);
  EXPECT_THROW(DdsCommandReader r(fleet, commands, dispatcher), std::runtime_error);
  // Dashboards read the acknowledgements too, and may not command.
  EXPECT_NO_THROW(DdsServiceOutputReader r(dashboard, acceptances, dispatcher));
  EXPECT_THROW(DdsCommandWriter w(dashboard), std::runtime_error);
  dispatcher.stop();
}

TEST(Security, PartitionOutsideTheGrantIsRefused) {
  TestPki fleet_only("--agents 0 --partition 'fleet-a*'");
  DdsParticipant inside(secure_config("fleet-a-" + unique_partition(), "service", fleet_only));
  EXPECT_NO_THROW(DdsServiceOutputWriter w(inside));
  DdsParticipant outside(secure_config("fleet-b-" + unique_partition(), "service", fleet_only));
  const std::string error = error_of([&] { DdsServiceOutputWriter w(outside); });
  EXPECT_NE(error.find("in partition 'fleet-b-"), std::string::npos) << error;
}

TEST(Security, DefaultPartitionIsCoveredByTheDefaultGrant) {
  DdsParticipant service(secure_config("", "service"));
  EXPECT_NO_THROW(DdsServiceOutputWriter w(service));
}

TEST(Security, MissingFilesAreNamed) {
  DdsConfig config = local_config(unique_partition());
  config.security = security_from_directory(pki().dir(), "agent-9");  // not in the PKI
  std::string error = error_of([&] { validate_config(config); });
  EXPECT_NE(error.find("dds.security.identity_certificate"), std::string::npos) << error;
  EXPECT_NE(error.find(pki().dir() + "/agent-9/cert.pem"), std::string::npos) << error;

  config.security = security_from_directory(pki().dir(), "service");
  config.security->private_key = "/nonexistent/key.pem";  // explicit path wins
  error = error_of([&] { DdsParticipant participant(config); });
  EXPECT_NE(error.find("dds.security.private_key: cannot read file '/nonexistent/key.pem'"),
            std::string::npos)
      << error;

  config.security = DdsSecurityConfig{};  // neither paths nor a directory
  error = error_of([&] { validate_config(config); });
  EXPECT_NE(error.find("dds.security.identity_ca: no file given"), std::string::npos) << error;

  config.security = security_from_directory(pki().dir() + "/absent", "service");
  error = error_of([&] { validate_config(config); });
  EXPECT_NE(error.find("dds.security.directory"), std::string::npos) << error;

  config.security = security_from_directory(pki().dir(), "");
  error = error_of([&] { validate_config(config); });
  EXPECT_NE(error.find("dds.security.identity: must name"), std::string::npos) << error;
  EXPECT_THROW(validate_config(config), std::invalid_argument);
}

TEST(Security, ExplicitPathsWork) {
  const std::string partition = unique_partition();
  const std::string d = pki().dir();
  DdsConfig config = local_config(partition, "punctual_test_explicit");
  DdsSecurityConfig sec;
  sec.identity_ca = d + "/identity_ca.pem";
  sec.identity_certificate = d + "/service/cert.pem";
  sec.private_key = d + "/service/key.pem";
  sec.permissions_ca = d + "/permissions_ca.pem";
  sec.governance = d + "/governance.p7s";
  sec.permissions = d + "/permissions.p7s";
  config.security = sec;
  DdsParticipant service(config);
  DdsParticipant dashboard(secure_config(partition, "dashboard"));
  DdsServiceOutputWriter writer(service);
  PredictionListener listener(dashboard);
  ASSERT_TRUE(writer.wait_for_prediction_readers(1, kMatch));
  writer.publish_prediction(sample_prediction());
  EXPECT_TRUE(listener.collector.wait_count(1, kDeliver));
}

TEST(Security, ForeignCertificateIsRefusedAtCreation) {
  TestPki other("--agents 0");
  DdsConfig config = secure_config(unique_partition(), "service");
  config.security->identity_certificate = other.dir() + "/service/cert.pem";
  config.security->private_key = other.dir() + "/service/key.pem";
  const std::string error = error_of([&] { DdsParticipant participant(config); });
  EXPECT_NE(error.find("dds.security: Fast DDS refused the credentials"), std::string::npos)
      << error;
}

TEST(Security, PropertiesAreFileUrisAndAbsentWhenSecurityIsOff) {
  DdsParticipant plain(local_config(unique_partition()));
  for (const auto& p : plain.native().get_qos().properties().properties()) {
    EXPECT_NE(p.name().rfind("dds.sec.", 0), 0u) << p.name();
  }
  EXPECT_FALSE(plain.config().security.has_value());

  DdsParticipant secure(secure_config(unique_partition(), "service"));
  std::map<std::string, std::string> props;
  for (const auto& p : secure.native().get_qos().properties().properties()) {
    props[p.name()] = p.value();
  }
  EXPECT_EQ(props["dds.sec.auth.plugin"], "builtin.PKI-DH");
  EXPECT_EQ(props["dds.sec.access.plugin"], "builtin.Access-Permissions");
  EXPECT_EQ(props["dds.sec.crypto.plugin"], "builtin.AES-GCM-GMAC");
  EXPECT_EQ(props["dds.sec.auth.builtin.PKI-DH.private_key"],
            "file://" + pki().dir() + "/service/key.pem");
  EXPECT_EQ(props["dds.sec.access.builtin.Access-Permissions.governance"],
            "file://" + pki().dir() + "/governance.p7s");
  // config() reports the resolved, absolute paths.
  EXPECT_EQ(secure.config().security->permissions, pki().dir() + "/permissions.p7s");
}

TEST(Security, GovernanceProtectsEverything) {
  std::ifstream in(pki().dir() + "/governance.xml");
  const std::string g((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto has = [&g](const std::string& s) { return g.find(s) != std::string::npos; };
  EXPECT_TRUE(has("<allow_unauthenticated_participants>false</allow_unauthenticated_participants>"));
  EXPECT_TRUE(has("<discovery_protection_kind>ENCRYPT</discovery_protection_kind>"));
  EXPECT_TRUE(has("<liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>"));
  EXPECT_TRUE(has("<topic_expression>*</topic_expression>"));
  EXPECT_TRUE(has("<data_protection_kind>ENCRYPT</data_protection_kind>"));
  EXPECT_FALSE(has("<data_protection_kind>NONE</data_protection_kind>"));
}

// ---- process exit ----------------------------------------------------------------------

// Runs the secure peer (a dashboard in its own process) in `mode` against a secure service
// writer of this process, and returns how it ended.
ExitStatus run_secure_peer(const std::string& mode, std::string& line) {
  const std::string partition = unique_partition();
  DdsParticipant service(secure_config(partition, "service"));
  DdsServiceOutputWriter writer(service);
  writer.publish_prediction(sample_prediction("robot-exit", 1.0));  // transient local
  ChildProcess peer({PUNCTUAL_SECURE_PEER, std::to_string(test_domain()), partition,
                     PUNCTUAL_QOS_FILE, pki().dir(), "dashboard", mode});
  // Fast DDS may log on stdout too: look for our line.
  const auto deadline = std::chrono::steady_clock::now() + kDeliver;
  line.clear();
  std::string l;
  while (std::chrono::steady_clock::now() < deadline &&
         peer.read_line(l, std::chrono::duration_cast<milliseconds>(
                               deadline - std::chrono::steady_clock::now()))) {
    if (l.rfind("received ", 0) == 0 || l.rfind("matched ", 0) == 0) {
      line = l;
      break;
    }
  }
  return peer.wait_status(kDeliver);
}

class SecureExit : public ::testing::TestWithParam<const char*> {};

TEST_P(SecureExit, ProcessExitsWithCodeZero) {
  std::string line;
  const ExitStatus status = run_secure_peer(GetParam(), line);
  EXPECT_EQ(line, "received robot-exit");
  ASSERT_FALSE(status.timed_out);
  EXPECT_EQ(status.signal, 0) << "killed by signal " << status.signal;
  EXPECT_TRUE(status.exited);
  EXPECT_EQ(status.code, 0);
}

// return: destructors; exit: std::exit with the participant alive; leak: never deleted.
INSTANTIATE_TEST_SUITE_P(Modes, SecureExit, ::testing::Values("return", "exit", "leak"));

// What the clean-up protects against: a Fast DDS 2.9.1 secure participant, matched with a
// peer and never deleted, crashes the process at exit. Should a fixed Fast DDS make this
// test fail, the exit handler of punctual::dds can go (deploy/security/README.md).
TEST(Security, FastDdsAloneCrashesAtExitWithoutTheCleanUp) {
  std::string line;
  const ExitStatus status = run_secure_peer("raw-leak", line);
  EXPECT_EQ(line, "matched 1");
  ASSERT_FALSE(status.timed_out);
  EXPECT_FALSE(status.exited && status.code == 0)
      << "Fast DDS no longer crashes at exit with a live secure participant";
}

}  // namespace
}  // namespace punctual
