#include <punctual/app/ServiceConfig.hpp>

#include <fstream>
#include <sstream>
#include <string>
#include <utility>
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
  EXPECT_DOUBLE_EQ(c.engine.summary_min_interval_s, 0.25);
  EXPECT_EQ(c.engine.rejection_log_per_s, 10u);
  ASSERT_EQ(c.environments.size(), 4u);
  EXPECT_EQ(c.environments[3].id, "paper-room-c1");  // the simulator's room, for first runs
  EXPECT_EQ(c.environments[0].id, "warehouse-a");
  EXPECT_EQ(c.environments[0].time_zone, "Europe/Lisbon");
  EXPECT_FALSE(c.engine.auxiliary.at("warehouse-a").enabled);
  const AuxiliarySetting& b = c.engine.auxiliary.at("warehouse-b");
  EXPECT_TRUE(b.enabled);
  EXPECT_EQ(b.criterion.kind, CriterionKind::TimeWindow);
  EXPECT_EQ(b.criterion.window.start_minute, 7 * 60);
  EXPECT_EQ(b.criterion.window.end_minute, 9 * 60 + 30);
  EXPECT_EQ(b.criterion.window.weekday_mask, 0x1f);
  EXPECT_EQ(b.mode, AuxiliaryMode::Manual);
  const AuxiliarySetting& a = c.engine.auxiliary.at("warehouse-c");
  EXPECT_EQ(a.mode, AuxiliaryMode::Auto);
  EXPECT_FALSE(a.enabled);
  EXPECT_EQ(a.automatic.window, 20u);
  EXPECT_EQ(a.automatic.enable_after_wrong, 3u);
  ASSERT_EQ(a.automatic.candidates.size(), 2u);
  EXPECT_EQ(a.automatic.candidates[0].kind, CriterionKind::LatestN);
  EXPECT_EQ(a.automatic.candidates[0].latest_n, 5);
  EXPECT_EQ(a.automatic.candidates[1].kind, CriterionKind::All);
  // The paper's formula decides unless told otherwise; early warnings are off.
  EXPECT_EQ(c.engine.predictor, PredictorKind::PaperFormula);
  EXPECT_DOUBLE_EQ(c.engine.probability.risk_threshold, 0.5);
  EXPECT_DOUBLE_EQ(c.engine.probability.min_sigma_s, 0.25);
  EXPECT_DOUBLE_EQ(c.engine.probability.obstacle_sigma_s, 4.0);
  EXPECT_TRUE(c.engine.probability.condition_on_outbound);
  EXPECT_FALSE(c.engine.probability.condition_on_velocity);
  EXPECT_FALSE(c.engine.early_warning.enabled);
  EXPECT_DOUBLE_EQ(c.engine.early_warning.min_interval_s, 1.0);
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
  EXPECT_EQ(c.engine.predictor, PredictorKind::PaperFormula);
  EXPECT_FALSE(c.engine.early_warning.enabled);
}

TEST(ServiceConfigTest, ThePredictorsBesideThePaperAreConfigured) {
  const ServiceConfig c = parse_service_config(R"(
prediction: {min_history: 4, predictor: probability}
probability: {risk_threshold: 0.3, min_sigma_s: 0.5, obstacle_sigma_s: 2.5,
              condition_on_outbound: false, condition_on_velocity: true}
early_warning: {enabled: true, risk_threshold: 0.7, min_interval_s: 2.5}
environments:
  - id: a
    auxiliary:
      mode: auto
      auto:
        window: 6
        enable_after_wrong: 2
        candidates:
          - {criterion: latest_n, latest_n: 4}
          - {criterion: time_window, window: {start: "22:00", end: "06:00"}}
  - id: b
    auxiliary: {mode: manual, enabled: true, criterion: all}
)");
  validate_config(c);
  EXPECT_EQ(c.engine.predictor, PredictorKind::MissProbability);
  EXPECT_DOUBLE_EQ(c.engine.probability.risk_threshold, 0.3);
  EXPECT_DOUBLE_EQ(c.engine.probability.min_sigma_s, 0.5);
  EXPECT_DOUBLE_EQ(c.engine.probability.obstacle_sigma_s, 2.5);
  EXPECT_FALSE(c.engine.probability.condition_on_outbound);
  EXPECT_TRUE(c.engine.probability.condition_on_velocity);
  EXPECT_TRUE(c.engine.early_warning.enabled);
  EXPECT_DOUBLE_EQ(c.engine.early_warning.risk_threshold, 0.7);
  EXPECT_DOUBLE_EQ(c.engine.early_warning.min_interval_s, 2.5);
  const AuxiliarySetting& a = c.engine.auxiliary.at("a");
  EXPECT_EQ(a.mode, AuxiliaryMode::Auto);
  EXPECT_EQ(a.automatic.window, 6u);
  EXPECT_EQ(a.automatic.enable_after_wrong, 2u);
  ASSERT_EQ(a.automatic.candidates.size(), 2u);
  EXPECT_EQ(a.automatic.candidates[0].latest_n, 4);
  EXPECT_EQ(a.automatic.candidates[1].kind, CriterionKind::TimeWindow);
  EXPECT_EQ(a.automatic.candidates[1].window.start_minute, 22 * 60);
  EXPECT_EQ(a.automatic.candidates[1].window.end_minute, 6 * 60);
  EXPECT_EQ(c.engine.auxiliary.at("b").mode, AuxiliaryMode::Manual);
  EXPECT_TRUE(c.engine.auxiliary.at("b").enabled);
  // An automatic environment without an auto block: the core's defaults.
  const ServiceConfig d = parse_service_config("environments: [{id: a, auxiliary: {mode: auto}}]");
  validate_config(d);
  EXPECT_EQ(d.engine.auxiliary.at("a").automatic.window, AutoAuxiliaryConfig{}.window);
  EXPECT_TRUE(d.engine.auxiliary.at("a").automatic.candidates.empty());
}

TEST(ServiceConfigTest, BadPredictorSettingsNameTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"prediction: {predictor: oracle}", "prediction.predictor"},
      {"prediction: {predictor: [paper]}", "prediction.predictor"},
      {"prediction: {predictor: probability, min_history: 1}", "prediction.min_history"},
      {"probability: {risk_threshold: 1.5}", "probability.risk_threshold"},
      {"probability: {risk_threshold: 0}", "probability.risk_threshold"},
      {"probability: {risk_threshold: high}", "probability.risk_threshold"},
      {"probability: {min_sigma_s: 0}", "probability.min_sigma_s"},
      {"probability: {obstacle_sigma_s: -1}", "probability.obstacle_sigma_s"},
      {"probability: {condition_on_outbound: maybe}", "probability.condition_on_outbound"},
      {"probability: {risk: 0.3}", "probability.risk"},
      {"probability: 0.5", "probability"},
      {"early_warning: {enabled: sometimes}", "early_warning.enabled"},
      {"early_warning: {risk_threshold: 1}", "early_warning.risk_threshold"},
      {"early_warning: {min_interval_s: -1}", "early_warning.min_interval_s"},
      {"early_warning: {interval: 3}", "early_warning.interval"},
      {"environments: [{id: a, auxiliary: {mode: sometimes}}]", "environments[0].auxiliary.mode"},
      {"environments: [{id: a, auxiliary: {mode: auto, enabled: true}}]",
       "environments[0].auxiliary.enabled"},
      {"environments: [{id: a, auxiliary: {mode: auto, criterion: all}}]",
       "environments[0].auxiliary.criterion"},
      {"environments: [{id: a, auxiliary: {auto: {window: 3}}}]", "environments[0].auxiliary.auto"},
      {"environments: [{id: a, auxiliary: {mode: auto, auto: {window: 0}}}]",
       "environments[0].auxiliary.auto.window"},
      {"environments: [{id: a, auxiliary: {mode: auto, auto: {size: 3}}}]",
       "environments[0].auxiliary.auto.size"},
      {"environments: [{id: a, auxiliary: {mode: auto, auto: {window: 2, enable_after_wrong: 3}}}]",
       "environments.a.auxiliary.auto.enable_after_wrong"},
      {"environments: [{id: a, auxiliary: {mode: auto, auto: {candidates: {criterion: all}}}}]",
       "environments[0].auxiliary.auto.candidates"},
      {"environments: [{id: a, auxiliary: {mode: auto, auto: {candidates: [{latest_n: 3}]}}}]",
       "environments[0].auxiliary.auto.candidates[0].criterion"},
      {"environments: [{id: a, auxiliary: {mode: auto, auto: {candidates: [{criterion: none}]}}}]",
       "environments.a.auxiliary.auto.candidates[0].criterion"},
      {"environments: [{id: a, auxiliary: {mode: auto, auto: {candidates: "
       "[{criterion: all}, {criterion: latest_n, latest_n: 0}]}}}]",
       "environments.a.auxiliary.auto.candidates[1]"},
  };
  for (const auto& [yaml, field] : cases) {
    SCOPED_TRACE(yaml);
    const std::string error = error_of(yaml);
    EXPECT_NE(error.find(field), std::string::npos) << error;
  }
}

TEST(ServiceConfigTest, PlausibilityBoundsAreReadAndCheckedAgainstTheirCeilings) {
  const ServiceConfig example = load_service_config(PUNCTUAL_EXAMPLE_CONFIG);
  EXPECT_DOUBLE_EQ(example.engine.plausibility.max_time_s, 1e6);
  EXPECT_DOUBLE_EQ(example.engine.plausibility.max_abs_coordinate_m, 1e5);
  EXPECT_DOUBLE_EQ(example.engine.plausibility.max_speed_mps, 20.0);
  EXPECT_EQ(example.engine.plausibility.max_obstacle_count, 256);
  const ServiceConfig c = parse_service_config(
      "plausibility: {max_time_s: 2e6, max_abs_coordinate_m: 5000, max_speed_mps: 3, "
      "max_obstacle_count: 100}");
  validate_config(c);
  EXPECT_DOUBLE_EQ(c.engine.plausibility.max_time_s, 2e6);
  EXPECT_DOUBLE_EQ(c.engine.plausibility.max_abs_coordinate_m, 5000.0);
  EXPECT_DOUBLE_EQ(c.engine.plausibility.max_speed_mps, 3.0);
  EXPECT_EQ(c.engine.plausibility.max_obstacle_count, 100);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"plausibility: {max_time_s: 1e12}", "plausibility.max_time_s: must be > 0 and <= 1e+09, got 1e+12"},
      {"plausibility: {max_time_s: 0}", "plausibility.max_time_s"},
      {"plausibility: {max_speed_mps: fast}", "plausibility.max_speed_mps"},
      {"plausibility: {max_abs_coordinate_m: -1}", "plausibility.max_abs_coordinate_m"},
      {"plausibility: {max_obstacle_count: 0}", "plausibility.max_obstacle_count"},
      {"plausibility: {max_time: 3}", "plausibility.max_time"},
  };
  for (const auto& [yaml, field] : cases) {
    SCOPED_TRACE(yaml);
    const std::string error = error_of(yaml);
    EXPECT_NE(error.find(field), std::string::npos) << error;
  }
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
  EXPECT_NE(error_of("engine: {summary_min_interval_s: -1}").find("engine.summary_min_interval_s"),
            std::string::npos);
  EXPECT_NE(error_of("engine: {rejection_log_per_s: 0}").find("engine.rejection_log_per_s"),
            std::string::npos);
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
                .find("environments[0].auxiliary.criterion"),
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

TEST(ServiceConfigTest, AnEnabledMechanismNeedsACriterionOtherThanNone) {
  const std::string none =
      error_of("environments: [{id: a}, {id: b, auxiliary: {enabled: true, criterion: none}}]");
  EXPECT_NE(none.find("environments[1].auxiliary.criterion"), std::string::npos) << none;
  EXPECT_NE(none.find("enabled"), std::string::npos) << none;
  EXPECT_NE(none.find("latest_n, all or time_window"), std::string::npos) << none;
  // none with the mechanism off is fine, and so is every other criterion when enabled.
  EXPECT_EQ(error_of("environments: [{id: a, auxiliary: {enabled: false, criterion: none}}]"),
            "");
  for (const char* criterion : {"latest_n", "all", "time_window"}) {
    EXPECT_EQ(error_of(std::string("environments: [{id: a, auxiliary: {enabled: true, "
                                   "criterion: ") +
                       criterion + "}}]"),
              "")
        << criterion;
  }
}

TEST(ServiceConfigTest, HistoryCapacityScopeIsPerEnvironment) {
  const ServiceConfig c = parse_service_config(
      "environments:\n"
      "  - {id: a}\n"
      "  - {id: b, history_capacity: 200, history_capacity_scope: route}\n"
      "  - {id: c, history_capacity_scope: environment}\n");
  validate_config(c);
  ASSERT_EQ(c.environments.size(), 3u);
  EXPECT_EQ(c.environments[0].history_capacity_scope, HistoryCapacityScope::Environment);
  EXPECT_EQ(c.environments[1].history_capacity_scope, HistoryCapacityScope::Route);
  EXPECT_EQ(c.environments[1].history_capacity, 200);
  EXPECT_EQ(c.environments[2].history_capacity_scope, HistoryCapacityScope::Environment);
  const std::string bad = error_of("environments: [{id: a, history_capacity_scope: robot}]");
  EXPECT_NE(bad.find("environments[0].history_capacity_scope"), std::string::npos) << bad;
  EXPECT_NE(bad.find("environment or route"), std::string::npos) << bad;
}

TEST(ServiceConfigTest, HistoryReadIsConfigured) {
  EXPECT_EQ(parse_service_config("").engine.history_read, HistoryRead::TaskStart);
  EXPECT_EQ(parse_service_config("prediction: {history_read: task_start}").engine.history_read,
            HistoryRead::TaskStart);
  const ServiceConfig goal = parse_service_config("prediction: {history_read: goal}");
  validate_config(goal);
  EXPECT_EQ(goal.engine.history_read, HistoryRead::Goal);
  const std::string bad = error_of("prediction: {history_read: finish}");
  EXPECT_NE(bad.find("prediction.history_read"), std::string::npos) << bad;
  EXPECT_NE(bad.find("task_start or goal"), std::string::npos) << bad;
}

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(ServiceConfigTest, TheTasksRetentionIsOffUnlessConfiguredAndCheckedAtStart) {
  const ServiceConfig off = parse_service_config("{}");
  EXPECT_FALSE(off.retention_days.has_value());
  const ServiceConfig on = parse_service_config(
      "store: {retention_days: 30, retention_interval_s: 600, retention_detach: true}");
  ASSERT_TRUE(on.retention_days.has_value());
  EXPECT_EQ(*on.retention_days, 30);
  EXPECT_EQ(on.retention_interval_s, 600.0);
  EXPECT_TRUE(on.retention_detach);
  EXPECT_NE(error_of("store: {retention_days: 0}").find("store.retention_days"),
            std::string::npos);
  EXPECT_NE(error_of("store: {retention_days: a month}").find("store.retention_days"),
            std::string::npos);
  EXPECT_NE(error_of("store: {retention_interval_s: 0.5}").find("store.retention_interval_s"),
            std::string::npos);
  EXPECT_NE(error_of("store: {retention_dayz: 3}").find("store.retention_dayz"),
            std::string::npos);
}

TEST(ServiceConfigTest, TheAuxiliaryRetentionIsOffUnlessConfiguredAndCheckedAtStart) {
  const ServiceConfig off = parse_service_config("{}");
  EXPECT_FALSE(off.auxiliary_retention_days.has_value());
  EXPECT_FALSE(off.auxiliary_max_per_trip.has_value());
  const ServiceConfig on = parse_service_config(
      "store: {auxiliary_retention_days: 90, auxiliary_max_per_trip: 50}");
  ASSERT_TRUE(on.auxiliary_retention_days.has_value());
  EXPECT_EQ(*on.auxiliary_retention_days, 90);
  ASSERT_TRUE(on.auxiliary_max_per_trip.has_value());
  EXPECT_EQ(*on.auxiliary_max_per_trip, 50);
  EXPECT_NO_THROW(validate_config(on));
  EXPECT_NE(error_of("store: {auxiliary_retention_days: 0}")
                .find("store.auxiliary_retention_days: must be >= 1 (days), got 0"),
            std::string::npos);
  EXPECT_NE(error_of("store: {auxiliary_retention_days: a year}")
                .find("store.auxiliary_retention_days"),
            std::string::npos);
  EXPECT_NE(error_of("store: {auxiliary_max_per_trip: 0}")
                .find("store.auxiliary_max_per_trip: must be within 1..2147483647 (records), "
                      "got 0"),
            std::string::npos);
  EXPECT_NE(error_of("store: {auxiliary_max_per_trip: many}").find("store.auxiliary_max_per_trip"),
            std::string::npos);
  EXPECT_NE(error_of("store: {auxiliary_max_per_trip: 3000000000}")
                .find("store.auxiliary_max_per_trip: must be within 1..2147483647"),
            std::string::npos);
}

TEST(ServiceConfigTest, AnAuxiliaryCapBelowALatestNCriterionIsRefused) {
  const std::string manual =
      "environments:\n"
      "  - id: wh\n"
      "    auxiliary: {enabled: true, criterion: latest_n, latest_n: 12}\n";
  EXPECT_EQ(error_of(manual + "store: {auxiliary_max_per_trip: 12}"), "");
  const std::string refused = error_of(manual + "store: {auxiliary_max_per_trip: 11}");
  EXPECT_NE(refused.find("environments.wh.auxiliary.latest_n: latest_n 12 needs more records "
                         "than store.auxiliary_max_per_trip keeps per trip (11)"),
            std::string::npos)
      << refused;
  // A criterion a command would turn on counts too; all and time windows need no count.
  EXPECT_NE(error_of("environments:\n  - id: wh\n"
                     "    auxiliary: {enabled: false, criterion: latest_n, latest_n: 5}\n"
                     "store: {auxiliary_max_per_trip: 4}")
                .find("environments.wh.auxiliary.latest_n"),
            std::string::npos);
  EXPECT_EQ(error_of("environments:\n  - id: wh\n"
                     "    auxiliary: {enabled: true, criterion: all}\n"
                     "store: {auxiliary_max_per_trip: 1}"),
            "");
  // The automatic mechanism's candidates, listed or its default latest 5.
  const std::string candidates =
      "environments:\n  - id: wh\n    auxiliary:\n      mode: auto\n      auto:\n"
      "        candidates:\n          - {criterion: all}\n"
      "          - {criterion: latest_n, latest_n: 9}\n";
  EXPECT_NE(error_of(candidates + "store: {auxiliary_max_per_trip: 8}")
                .find("environments.wh.auxiliary.auto.candidates[1].latest_n"),
            std::string::npos);
  EXPECT_EQ(error_of(candidates + "store: {auxiliary_max_per_trip: 9}"), "");
  EXPECT_NE(error_of("environments:\n  - id: wh\n    auxiliary: {mode: auto}\n"
                     "store: {auxiliary_max_per_trip: 4}")
                .find("environments.wh.auxiliary.auto.candidates"),
            std::string::npos);
}

TEST(ServiceConfigTest, TheShippedFileDocumentsItsSettings) {
  const std::string yaml = file_text(PUNCTUAL_EXAMPLE_CONFIG);
  ASSERT_FALSE(yaml.empty());
  // The time window's end is exclusive, at minute granularity.
  EXPECT_NE(yaml.find("end is exclusive"), std::string::npos);
  EXPECT_NE(yaml.find("history_capacity_scope"), std::string::npos);
  EXPECT_NE(yaml.find("history_read"), std::string::npos);
  // The criteria offered for an enabled mechanism are those that work when enabled.
  EXPECT_EQ(yaml.find("# none, latest_n, all, time_window"), std::string::npos);
  const ServiceConfig c = load_service_config(PUNCTUAL_EXAMPLE_CONFIG);
  EXPECT_EQ(c.engine.history_read, HistoryRead::TaskStart);
  ASSERT_EQ(c.environments.size(), 4u);
  EXPECT_EQ(c.environments[0].history_capacity_scope, HistoryCapacityScope::Route);
  EXPECT_EQ(c.environments[1].history_capacity_scope, HistoryCapacityScope::Environment);
}

TEST(ServiceConfigTest, TheShippedFilePassesCheckConfig) {
  const std::string file = PUNCTUAL_EXAMPLE_CONFIG;
  std::vector<const char*> argv = {"punctual-service", "--config", file.c_str(),
                                   "--check-config"};
  const CommandLine cl = parse_command_line(static_cast<int>(argv.size()), argv.data());
  EXPECT_EQ(cl.exit_code, 0);
  ASSERT_TRUE(cl.config);
  EXPECT_TRUE(cl.check_only);
}

TEST(ServiceConfigTest, EnvironmentsAndDiscoveryServersAreReadAndChecked) {
  ServiceConfig c = parse_service_config(
      "dds:\n  environments: [wh-a, wh-b]\n"
      "  discovery: [udp://10.0.0.1:11811, udp://10.0.0.2:11811]\n");
  EXPECT_EQ(c.dds.environments, (std::vector<std::string>{"wh-a", "wh-b"}));
  EXPECT_EQ(c.dds.discovery,
            (std::vector<std::string>{"udp://10.0.0.1:11811", "udp://10.0.0.2:11811"}));
  EXPECT_NO_THROW(validate_config(c));
  // One string, comma-separated, as on the command line.
  c = parse_service_config("dds: {environments: 'wh-a, wh-b'}\n");
  EXPECT_EQ(c.dds.environments, (std::vector<std::string>{"wh-a", "wh-b"}));
  EXPECT_TRUE(parse_service_config("").dds.environments.empty());
  EXPECT_NE(error_of("dds: {environments: ['*']}").find("dds.environments: a service owns"),
            std::string::npos);
  EXPECT_NE(error_of("dds: {environments: [a/b]}").find("dds.environments: 'a/b'"),
            std::string::npos);
  EXPECT_NE(error_of("dds: {environments: {a: 1}}").find("dds.environments"), std::string::npos);
  EXPECT_NE(error_of("dds: {discovery: [10.0.0.1]}").find("dds.discovery: '10.0.0.1'"),
            std::string::npos);

  // Shards on one database keep separate journals; an unsharded service keeps its old one.
  ServiceConfig plain = parse_service_config("database: {conninfo: 'dbname=p'}\n");
  ServiceConfig north = plain;
  north.dds.environments = {"wh-n", "wh-a"};
  ServiceConfig south = plain;
  south.dds.environments = {"wh-s"};
  EXPECT_EQ(journal_dir_for(north), journal_dir_for(plain) + "-env-wh-a+wh-n");
  EXPECT_EQ(journal_dir_for(south), journal_dir_for(plain) + "-env-wh-s");

  std::vector<const char*> argv = {"punctual-service", "--environments", "wh-c,wh-d",
                                   "--discovery", "udp://10.1.0.1:11811"};
  CommandLine cl = parse_command_line(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(cl.config);
  EXPECT_EQ(cl.config->dds.environments, (std::vector<std::string>{"wh-c", "wh-d"}));
  EXPECT_EQ(cl.config->dds.discovery, std::vector<std::string>{"udp://10.1.0.1:11811"});
  std::vector<const char*> bad = {"punctual-service", "--discovery", "udp://nowhere"};
  cl = parse_command_line(static_cast<int>(bad.size()), bad.data());
  EXPECT_FALSE(cl.config);
  EXPECT_EQ(cl.exit_code, 2);
}

TEST(ServiceConfigTest, DiscoveryServersMayBeIpv6InBrackets) {
  // In YAML an IPv6 locator is quoted (brackets are YAML syntax), except with udp:// in a
  // block list.
  ServiceConfig c = parse_service_config(
      "dds:\n  discovery: ['[2001:db8::1]:11811', udp://10.0.0.2:11811]\n");
  EXPECT_EQ(c.dds.discovery,
            (std::vector<std::string>{"[2001:db8::1]:11811", "udp://10.0.0.2:11811"}));
  EXPECT_NO_THROW(validate_config(c));
  c = parse_service_config("dds:\n  discovery:\n    - udp://[::1]:11811\n    - \"[::1]:11812\"\n");
  EXPECT_EQ(c.dds.discovery, (std::vector<std::string>{"udp://[::1]:11811", "[::1]:11812"}));
  EXPECT_NO_THROW(validate_config(c));
  const std::string unquoted = error_of("dds:\n  discovery: [[::1]:11811]\n");
  EXPECT_NE(unquoted.find("dds.discovery"), std::string::npos) << unquoted;
  EXPECT_NE(unquoted.find("quote IPv6 locators"), std::string::npos) << unquoted;
  // In a flow list even udp://[::1]:11811 must be quoted: YAML itself refuses it.
  EXPECT_NE(error_of("dds:\n  discovery: [udp://[::1]:11811]\n").find("not valid YAML"),
            std::string::npos);
  const std::string no_brackets = error_of("dds: {discovery: ['2001:db8::1:11811']}\n");
  EXPECT_NE(no_brackets.find("dds.discovery: '2001:db8::1:11811': an IPv6 address goes in "
                             "brackets"),
            std::string::npos)
      << no_brackets;

  std::vector<const char*> argv = {"punctual-service", "--discovery",
                                   "[2001:db8::1]:11811,udp://10.0.0.2:11811"};
  CommandLine cl = parse_command_line(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(cl.config);
  EXPECT_EQ(cl.config->dds.discovery,
            (std::vector<std::string>{"[2001:db8::1]:11811", "udp://10.0.0.2:11811"}));
  for (const char* wrong : {"[2001:db8::1:11811", "[fe80::1%eth0]:11811", "[::1]:70000"}) {
    std::vector<const char*> bad = {"punctual-service", "--discovery", wrong};
    cl = parse_command_line(static_cast<int>(bad.size()), bad.data());
    EXPECT_FALSE(cl.config) << wrong;
    EXPECT_EQ(cl.exit_code, 2) << wrong;
  }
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

TEST(ServiceConfigTest, DdsSecurityFromTheFileAndTheFlags) {
  // Off unless asked for.
  EXPECT_FALSE(parse_service_config("").dds.security.has_value());
  // A directory relative to the file's folder, the default identity "service".
  ServiceConfig c = parse_service_config("dds:\n  security:\n    directory: pki\n", "/etc/punctual");
  ASSERT_TRUE(c.dds.security.has_value());
  EXPECT_EQ(c.dds.security->directory, "/etc/punctual/pki");
  EXPECT_EQ(c.dds.security->identity, "service");
  // Explicit paths and another identity.
  c = parse_service_config(
      "dds:\n  security:\n    identity: service-2\n    private_key: /k/key.pem\n"
      "    governance: gov.p7s\n",
      "/etc/punctual");
  ASSERT_TRUE(c.dds.security.has_value());
  EXPECT_EQ(c.dds.security->identity, "service-2");
  EXPECT_EQ(c.dds.security->private_key, "/k/key.pem");
  EXPECT_EQ(c.dds.security->governance, "/etc/punctual/gov.p7s");
  // Unknown keys are errors.
  EXPECT_NE(error_of("dds:\n  security:\n    directroy: /pki\n").find("dds.security"), std::string::npos);
  // Files that are not there are named when the configuration is validated.
  const std::string missing = error_of("dds:\n  security:\n    directory: /nonexistent/pki\n");
  EXPECT_NE(missing.find("dds.security."), std::string::npos) << missing;
  EXPECT_NE(missing.find("/nonexistent/pki"), std::string::npos) << missing;
  // Flags: --security-dir (identity from the file, else "service"), --security-identity.
  ConfigOverrides o;
  o.security_dir = "/srv/pki";
  apply_overrides(c, o);
  EXPECT_EQ(c.dds.security->directory, "/srv/pki");
  EXPECT_EQ(c.dds.security->identity, "service-2");
  EXPECT_TRUE(c.dds.security->private_key.empty());  // the flag's directory replaces the file's paths
  ServiceConfig plain = parse_service_config("");
  ConfigOverrides only_identity;
  only_identity.security_identity = "service";
  try {
    apply_overrides(plain, only_identity);
    FAIL() << "accepted --security-identity without a directory";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--security-identity"), std::string::npos) << e.what();
  }
  o.security_identity = "service-3";
  apply_overrides(plain, o);
  EXPECT_EQ(plain.dds.security->identity, "service-3");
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
  EXPECT_EQ(cl.config->environments.size(), 4u);  // from the file

  std::vector<const char*> predictors = {
      "punctual-service", "--config",         file.c_str(),          "--predictor",
      "probability",      "--risk-threshold", "0.3",                 "--early-warning",
      "--early-warning-threshold", "0.8"};
  const CommandLine p =
      parse_command_line(static_cast<int>(predictors.size()), predictors.data());
  ASSERT_TRUE(p.config);
  EXPECT_EQ(p.config->engine.predictor, PredictorKind::MissProbability);
  EXPECT_DOUBLE_EQ(p.config->engine.probability.risk_threshold, 0.3);
  EXPECT_TRUE(p.config->engine.early_warning.enabled);
  EXPECT_DOUBLE_EQ(p.config->engine.early_warning.risk_threshold, 0.8);
  // --no-early-warning turns off what the file turns on.
  ServiceConfig on = parse_service_config("early_warning: {enabled: true}");
  ConfigOverrides no;
  no.early_warning = false;
  apply_overrides(on, no);
  EXPECT_FALSE(on.engine.early_warning.enabled);
  std::vector<const char*> off = {"punctual-service", "--early-warning", "--no-early-warning"};
  const CommandLine o = parse_command_line(static_cast<int>(off.size()), off.data());
  ASSERT_TRUE(o.config);
  EXPECT_FALSE(o.config->engine.early_warning.enabled);
  for (const std::vector<const char*>& wrong :
       {std::vector<const char*>{"punctual-service", "--predictor", "oracle"},
        std::vector<const char*>{"punctual-service", "--risk-threshold", "2"},
        std::vector<const char*>{"punctual-service", "--early-warning-threshold", "0"},
        std::vector<const char*>{"punctual-service", "--predictor", "probability",
                                 "--min-history", "1"}}) {
    const CommandLine w = parse_command_line(static_cast<int>(wrong.size()), wrong.data());
    EXPECT_FALSE(w.config) << wrong[1];
    EXPECT_EQ(w.exit_code, 2) << wrong[1];
  }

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

TEST(ServiceConfigTest, ADuplicateKeyIsAnErrorNamingItsPathAndBothLines) {
  EXPECT_EQ(error_of("prediction:\n  min_history: 3\nprediction:\n  min_history: 7\n"),
            "prediction: duplicate key at lines 1 and 3 (give each key once; the first would "
            "win)");
  EXPECT_NE(error_of("engine:\n  held_events: 1\n  remembered_tasks: 9\n  held_events: 2\n")
                .find("engine.held_events: duplicate key at lines 2 and 4"),
            std::string::npos);
  EXPECT_NE(error_of("environments:\n  - id: a\n  - id: b\n    time_zone: UTC\n"
                     "    time_zone: Europe/Lisbon\n")
                .find("environments[1].time_zone: duplicate key at lines 4 and 5"),
            std::string::npos);
  // The same key in two different mappings is no duplicate.
  EXPECT_EQ(error_of("environments:\n  - id: a\n  - id: b\n"), "");
}

TEST(ServiceConfigTest, CommandsAndUnknownEnvironmentsAreOffUnlessConfigured) {
  const ServiceConfig d = parse_service_config("");
  EXPECT_FALSE(d.commands_enabled);
  EXPECT_FALSE(d.engine.accept_unknown_environments);
  const ServiceConfig example = load_service_config(PUNCTUAL_EXAMPLE_CONFIG);
  EXPECT_FALSE(example.commands_enabled);
  EXPECT_FALSE(example.engine.accept_unknown_environments);
  const ServiceConfig on =
      parse_service_config("commands: {enabled: true}\nengine: {accept_unknown_environments: true}");
  EXPECT_TRUE(on.commands_enabled);
  EXPECT_TRUE(on.engine.accept_unknown_environments);
  EXPECT_NE(error_of("commands: {enabled: 2}").find("commands.enabled"), std::string::npos);
  EXPECT_NE(error_of("commands: {enable: true}").find("commands.enable: unknown key"),
            std::string::npos);
}

TEST(ServiceConfigTest, EveryAuxiliaryFieldIsValidatedWhetherEnabledOrNot) {
  for (const char* yaml :
       {"environments: [{id: a, auxiliary: {enabled: false, criterion: latest_n, latest_n: -5}}]",
        "environments: [{id: a, auxiliary: {enabled: false, latest_n: 0}}]"}) {
    SCOPED_TRACE(yaml);
    EXPECT_NE(error_of(yaml).find("latest_n"), std::string::npos) << error_of(yaml);
  }
  EXPECT_EQ(error_of("environments: [{id: a, auxiliary: {enabled: false, criterion: latest_n, "
                     "latest_n: 5}}]"),
            "");
}

TEST(ServiceConfigTest, MaxStringLengthIsBoundedByTheWire) {
  EXPECT_NE(error_of("engine: {max_string_length: 100000}")
                .find("engine.max_string_length: must be within 1..64"),
            std::string::npos);
  EXPECT_NE(error_of("engine: {max_string_length: 65}").find("engine.max_string_length"),
            std::string::npos);
  EXPECT_EQ(error_of("engine: {max_string_length: 64}"), "");
}

TEST(ServiceConfigTest, CheckStartableRefusesABadConninfoAndMissingProfiles) {
  auto startable_error = [](const std::string& yaml) {
    try {
      check_startable(parse_service_config(yaml));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(startable_error("database: {conninfo: \"host=localhost port\"}")
                .find("database.conninfo: not a libpq connection string"),
            std::string::npos);
  EXPECT_NE(startable_error("database: {conninfo: \"postgresql://[::1\"}").find("database.conninfo"),
            std::string::npos);
  const std::string qos = PUNCTUAL_QOS_FILE;
  EXPECT_NE(startable_error("dds: {profiles_file: " + qos + ", participant_profile: nope}")
                .find("dds.participant_profile: no profile 'nope'"),
            std::string::npos);
  EXPECT_EQ(startable_error("database: {conninfo: \"host=localhost port=5432 dbname=x\"}\n"
                            "dds: {profiles_file: " + qos + "}"),
            "");
}

}  // namespace
}  // namespace punctual

namespace punctual {
namespace {

// Values of a shape no field check foresaw were uncaught YAML conversions: the process
// aborted (also the systemd pre-start --check-config). Each is now an error with its field.
TEST(ServiceConfigTest, TheMetricsEndpointIsOffUnlessGivenAValidAddress) {
  EXPECT_EQ(parse_service_config("").metrics_listen, "");
  EXPECT_EQ(load_service_config(PUNCTUAL_EXAMPLE_CONFIG).metrics_listen, "");
  EXPECT_EQ(parse_service_config("metrics:\n  listen: 127.0.0.1:9464\n").metrics_listen,
            "127.0.0.1:9464");
  EXPECT_NE(error_of("metrics:\n  listen: nowhere\n").find("metrics.listen: must be HOST:PORT"),
            std::string::npos)
      << error_of("metrics:\n  listen: nowhere\n");
  EXPECT_NE(error_of("metrics:\n  listen: 127.0.0.1:99999\n").find("metrics.listen: port"),
            std::string::npos);
  EXPECT_NE(error_of("metrics:\n  listen: example.org:9464\n").find("metrics.listen: host"),
            std::string::npos);
  EXPECT_NE(error_of("metrics:\n  port: 9464\n").find("metrics.port: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of("metrics:\n  listen: 127.0.0.1:1\n  listen: 127.0.0.1:2\n")
                .find("metrics.listen: duplicate key"),
            std::string::npos);
  std::vector<const char*> argv = {"punctual-service", "--metrics-listen", "[::1]:9000"};
  const CommandLine cl = parse_command_line(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(cl.config);
  EXPECT_EQ(cl.config->metrics_listen, "[::1]:9000");
  std::vector<const char*> bad = {"punctual-service", "--metrics-listen", "9000"};
  EXPECT_EQ(parse_command_line(static_cast<int>(bad.size()), bad.data()).exit_code, 2);
}

TEST(ServiceConfigTest, ValuesOfAnUnforeseenShapeAreErrorsNotAborts) {
  const std::string env_head =
      "environments:\n  - id: wh\n    auxiliary:\n      enabled: true\n"
      "      criterion: time_window\n      window:\n        start: \"07:00\"\n"
      "        end: \"09:00\"\n";
  const std::pair<std::string, std::string> cases[] = {
      {env_head + "        weekdays: [[mon]]\n", "weekdays"},
      {env_head + "        months: [{jan: 1}]\n", "months"},
      {"? [a, b]\n: 1\n", "config"},
      {"prediction:\n  ? {x: 1}\n  : 2\n", "prediction"},
  };
  for (const auto& [yaml, field] : cases) {
    SCOPED_TRACE(yaml);
    try {
      parse_service_config(yaml);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace punctual

namespace punctual {
namespace {

TEST(ServiceConfigTest, TheStandbyIsConfiguredAndNeedsItsEnvironments) {
  EXPECT_FALSE(parse_service_config("").standby);
  EXPECT_FALSE(load_service_config(PUNCTUAL_EXAMPLE_CONFIG).standby);
  const ServiceConfig c =
      parse_service_config("service: {standby: true}\nenvironments: [{id: wh-a}]\n");
  EXPECT_TRUE(c.standby);
  EXPECT_NE(error_of("service: {standby: maybe}").find("service.standby"), std::string::npos);
  EXPECT_NE(error_of("service: {stand_by: true}").find("service.stand_by"), std::string::npos);
  // Leadership is per environment: a standby for no environment is refused.
  EXPECT_NE(error_of("service: {standby: true}").find("service.standby"), std::string::npos);

  const std::string file = PUNCTUAL_EXAMPLE_CONFIG;
  std::vector<const char*> argv = {"punctual-service", "--config", file.c_str(), "--standby"};
  const CommandLine cl = parse_command_line(static_cast<int>(argv.size()), argv.data());
  ASSERT_TRUE(cl.config);
  EXPECT_TRUE(cl.config->standby);
}

}  // namespace
}  // namespace punctual
