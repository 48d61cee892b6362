#include <punctual/app/ServiceConfig.hpp>

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace punctual {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    ServiceConfig c = parse_service_config(yaml);
    validate_config(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ServiceConfigTest, TheExampleFileLoadsAndValidates) {
  const ServiceConfig c = load_service_config(PUNCTUAL_EXAMPLE_CONFIG);
  validate_config(c);
  EXPECT_EQ(c.engine.prediction.min_history, 10u);
  EXPECT_EQ(c.engine.prediction.tmo_policy, TmoPolicy::Fixed);
  EXPECT_DOUBLE_EQ(c.engine.matching.tolerance_m, 0.25);
  ASSERT_EQ(c.environments.size(), 2u);
  EXPECT_EQ(c.environments[0].id, "warehouse-a");
  EXPECT_EQ(c.environments[0].time_zone, "Europe/Lisbon");
  EXPECT_FALSE(c.engine.auxiliary.at("warehouse-a").enabled);
  const AuxiliarySetting& b = c.engine.auxiliary.at("warehouse-b");
  EXPECT_TRUE(b.enabled);
  EXPECT_EQ(b.criterion.kind, CriterionKind::TimeWindow);
  EXPECT_EQ(b.criterion.window.start_minute, 7 * 60);
  EXPECT_EQ(b.criterion.window.end_minute, 9 * 60 + 30);
  EXPECT_EQ(b.criterion.window.weekday_mask, 0x1f);
  // Relative paths are relative to the file's folder.
  EXPECT_NE(c.dds.profiles_file.find("deploy/qos/punctual_profiles.xml"), std::string::npos)
      << c.dds.profiles_file;
}

TEST(ServiceConfigTest, AnEmptyConfigIsTheDefaults) {
  const ServiceConfig c = parse_service_config("");
  validate_config(c);
  EXPECT_EQ(c.dds.domain_id, 0);
  EXPECT_EQ(c.engine.prediction.min_history, 10u);
  EXPECT_TRUE(c.engine.auxiliary.empty());
}

TEST(ServiceConfigTest, ErrorsNameTheField) {
  EXPECT_NE(error_of("prediction: {min_history: 0}").find("prediction.min_history"),
            std::string::npos);
  EXPECT_NE(error_of("prediction: {min_history: lots}").find("prediction.min_history"),
            std::string::npos);
  EXPECT_NE(error_of("prediction: {tmo_policy: sometimes}").find("prediction.tmo_policy"),
            std::string::npos);
  EXPECT_NE(error_of("prediction: {tmo_per_moving_obstacle_s: -1}")
                .find("prediction.tmo_per_moving_obstacle_s"),
            std::string::npos);
  EXPECT_NE(error_of("prediction: {min_histroy: 3}").find("prediction.min_histroy"),
            std::string::npos);
  EXPECT_NE(error_of("colour: blue").find("colour"), std::string::npos);
  EXPECT_NE(error_of("matching: {tolerance_m: 0}").find("matching.tolerance_m"),
            std::string::npos);
  EXPECT_NE(error_of("dds: {domain_id: 300}").find("dds.domain_id"), std::string::npos);
  EXPECT_NE(error_of("dds: {profiles_file: /nonexistent.xml}").find("dds.profiles_file"),
            std::string::npos);
  EXPECT_NE(error_of("dds: {delivery: sometimes}").find("dds.delivery"), std::string::npos);
  EXPECT_NE(error_of("database: {connect_timeout_s: 0}").find("database.connect_timeout_s"),
            std::string::npos);
  EXPECT_NE(error_of("logging: {level: loud}").find("logging.level"), std::string::npos);
  EXPECT_NE(error_of("environments: [{time_zone: UTC}]").find("environments[0].id"),
            std::string::npos);
  EXPECT_NE(error_of("environments: [{id: a, time_zone: Mars/Olympus}]")
                .find("environments[0].time_zone"),
            std::string::npos);
  EXPECT_NE(error_of("environments: [{id: a}, {id: a}]").find("environments[1].id"),
            std::string::npos);
  EXPECT_NE(error_of("environments: [{id: a, history_capacity: 0}]")
                .find("environments[0].history_capacity"),
            std::string::npos);
  EXPECT_NE(error_of("environments: [{id: a, auxiliary: {enabled: true}}]")
                .find("environments.a.auxiliary.criterion.kind"),
            std::string::npos);
  EXPECT_NE(error_of("environments: [{id: a, auxiliary: {criterion: newest}}]")
                .find("environments[0].auxiliary.criterion"),
            std::string::npos);
  EXPECT_NE(error_of("environments: [{id: a, auxiliary: {window: {start: '25:00'}}}]")
                .find("environments[0].auxiliary.window.start"),
            std::string::npos);
  EXPECT_NE(error_of("environments: [{id: a, auxiliary: {window: {weekdays: [funday]}}}]")
                .find("environments[0].auxiliary.window.weekdays"),
            std::string::npos);
  EXPECT_NE(error_of("prediction: [1, 2]").find("prediction"), std::string::npos);
  EXPECT_NE(error_of("{unclosed").find("not valid YAML"), std::string::npos);
}

TEST(ServiceConfigTest, OverridesReplaceTheFile) {
  ServiceConfig c = parse_service_config(
      "prediction: {min_history: 7, tmo_policy: fixed}\nmatching: {tolerance_m: 0.5}\n"
      "dds: {domain_id: 3}\nlogging: {level: info}\n");
  ConfigOverrides o;
  o.database = "dbname=other";
  o.domain_id = 9;
  o.min_history = 2;
  o.tolerance_m = 0.1;
  o.tmo_policy = "observed";
  o.log_level = "debug";
  o.partition = "p";
  apply_overrides(c, o);
  validate_config(c);
  EXPECT_EQ(c.database.conninfo, "dbname=other");
  EXPECT_EQ(c.dds.domain_id, 9);
  EXPECT_EQ(c.dds.partition, "p");
  EXPECT_EQ(c.engine.prediction.min_history, 2u);
  EXPECT_DOUBLE_EQ(c.engine.matching.tolerance_m, 0.1);
  EXPECT_EQ(c.engine.prediction.tmo_policy, TmoPolicy::Observed);
  EXPECT_EQ(c.log_level, "debug");

  ConfigOverrides bad;
  bad.tmo_policy = "sometimes";
  try {
    apply_overrides(c, bad);
    FAIL() << "accepted --tmo-policy sometimes";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--tmo-policy"), std::string::npos) << e.what();
  }
  bad = ConfigOverrides{};
  bad.min_history = 0;
  EXPECT_THROW(apply_overrides(c, bad), std::invalid_argument);
}

TEST(ServiceConfigTest, TheCommandLineReadsTheFileAndOverridesIt) {
  const std::string file = PUNCTUAL_EXAMPLE_CONFIG;
  std::vector<const char*> argv = {"punctual-service", "--config",      file.c_str(),
                                   "--min-history",    "4",             "--tolerance",
                                   "0.4",              "--tmo-policy",  "observed",
                                   "--domain",         "12",            "--database",
                                   "dbname=x",         "--log-level",   "warn"};
  const CommandLine cl = parse_command_line(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(cl.config);
  EXPECT_EQ(cl.config->engine.prediction.min_history, 4u);
  EXPECT_DOUBLE_EQ(cl.config->engine.matching.tolerance_m, 0.4);
  EXPECT_EQ(cl.config->engine.prediction.tmo_policy, TmoPolicy::Observed);
  EXPECT_EQ(cl.config->dds.domain_id, 12);
  EXPECT_EQ(cl.config->database.conninfo, "dbname=x");
  EXPECT_EQ(cl.config->log_level, "warn");
  EXPECT_EQ(cl.config->environments.size(), 2u);  // from the file

  std::vector<const char*> bad = {"punctual-service", "--min-history", "0"};
  const CommandLine b = parse_command_line(static_cast<int>(bad.size()), bad.data());
  EXPECT_FALSE(b.config);
  EXPECT_EQ(b.exit_code, 2);
  std::vector<const char*> unknown = {"punctual-service", "--frobnicate"};
  EXPECT_NE(parse_command_line(static_cast<int>(unknown.size()), unknown.data()).exit_code, 0);
  std::vector<const char*> missing = {"punctual-service", "--config", "/nonexistent.yaml"};
  const CommandLine m = parse_command_line(static_cast<int>(missing.size()), missing.data());
  EXPECT_FALSE(m.config);
  EXPECT_EQ(m.exit_code, 2);
}

}  // namespace
}  // namespace punctual
