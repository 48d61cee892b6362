#include <punctual/app/ServiceConfig.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Formula.hpp>
#include <punctual/core/Matching.hpp>
#include <punctual/core/Plausibility.hpp>
#include <punctual/core/Predictors.hpp>
#include <punctual/app/YamlKeys.hpp>
#include <punctual/metrics/MetricsServer.hpp>

namespace punctual {

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

// Unknown keys are errors: a misspelt setting must not silently fall back to its default.
void check_keys(const YAML::Node& node, const std::string& path,
                const std::set<std::string>& allowed) {
  if (!node.IsMap()) fail(path.empty() ? "config" : path, "must be a mapping");
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) {
      fail(path.empty() ? "config" : path, "keys must be plain names, not lists or mappings");
    }
    const std::string key = kv.first.as<std::string>();
    if (allowed.count(key) == 0) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(join(path, key), "unknown key (known here: " + list + ")");
    }
  }
}

template <typename T>
bool read(const YAML::Node& node, const char* key, const std::string& path, T& out,
          const char* type) {
  const YAML::Node v = node[key];
  if (!v) return false;
  if (!v.IsScalar()) fail(join(path, key), std::string("must be ") + type);
  try {
    out = v.as<T>();
  } catch (const YAML::Exception&) {
    fail(join(path, key), std::string("must be ") + type + ", got '" + v.Scalar() + "'");
  }
  return true;
}

std::string resolve(const std::string& path, const std::string& base_dir) {
  if (path.empty() || path.front() == '/' || base_dir.empty() || base_dir == ".") return path;
  return base_dir + "/" + path;
}

int parse_clock(const std::string& text, const std::string& field) {
  int h = -1;
  int m = -1;
  char colon = 0;
  std::istringstream in(text);
  in >> h >> colon >> m;
  if (!in || colon != ':' || h < 0 || h > 23 || m < 0 || m > 59 || !in.eof()) {
    fail(field, "must be a time of day HH:MM, got '" + text + "'");
  }
  return h * 60 + m;
}

template <typename Mask>
Mask parse_names(const YAML::Node& node, const std::string& field,
                 const std::vector<std::string>& names) {
  if (!node.IsSequence()) fail(field, "must be a list");
  Mask mask = 0;
  for (const auto& item : node) {
    if (!item.IsScalar()) fail(field, "must be a list of names, not of lists or mappings");
    const std::string name = item.as<std::string>();
    bool found = false;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) {
        mask = static_cast<Mask>(mask | (1u << i));
        found = true;
      }
    }
    if (!found) {
      std::string list;
      for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
      fail(field, "unknown name '" + name + "' (" + list + ")");
    }
  }
  return mask;
}

// A list of strings at `key`: a YAML sequence, or one string of comma-separated items.
bool read_list(const YAML::Node& node, const char* key, const std::string& path,
               std::vector<std::string>& out) {
  const YAML::Node v = node[key];
  if (!v || v.IsNull()) return false;
  if (v.IsScalar()) {
    out = split_list(v.Scalar());
    return true;
  }
  if (!v.IsSequence()) fail(join(path, key), "must be a list of strings");
  out.clear();
  for (const auto& item : v) {
    if (!item.IsScalar()) {
      // `[::1]:11811` unquoted is a YAML list (and a mapping), not a string.
      const std::string hint = std::string(key) == "discovery"
                                   ? " (quote IPv6 locators, brackets are YAML syntax: "
                                     "'[::1]:11811')"
                                   : "";
      fail(join(path, key), "must be a list of strings, not of lists or mappings" + hint);
    }
    out.push_back(item.Scalar());
  }
  return true;
}

std::size_t read_count(const YAML::Node& node, const char* key, const std::string& path,
                       std::size_t fallback, long long minimum) {
  long long v = static_cast<long long>(fallback);
  read(node, key, path, v, "an integer");
  if (v < minimum) fail(join(path, key), "must be >= " + std::to_string(minimum));
  return static_cast<std::size_t>(v);
}

// The keys "criterion", "latest_n" and "window" of `node` into `out`.
void parse_criterion(const YAML::Node& node, const std::string& path, AuxiliaryCriterion& out) {
  std::string kind = "none";
  if (read(node, "criterion", path, kind, "a criterion name")) {
    try {
      out.kind = parse_criterion_kind(kind);
    } catch (const std::invalid_argument&) {
      fail(join(path, "criterion"),
           "must be none, latest_n, all or time_window, got '" + kind + "'");
    }
  }
  read(node, "latest_n", path, out.latest_n, "an integer");
  if (const YAML::Node w = node["window"]) {
    const std::string wpath = join(path, "window");
    check_keys(w, wpath, {"start", "end", "weekdays", "months"});
    std::string text;
    if (read(w, "start", wpath, text, "HH:MM")) {
      out.window.start_minute = parse_clock(text, join(wpath, "start"));
    }
    if (read(w, "end", wpath, text, "HH:MM")) {
      out.window.end_minute = parse_clock(text, join(wpath, "end"));
    }
    if (w["weekdays"]) {
      out.window.weekday_mask = parse_names<std::uint8_t>(
          w["weekdays"], join(wpath, "weekdays"), {"mon", "tue", "wed", "thu", "fri", "sat", "sun"});
    }
    if (w["months"]) {
      out.window.month_mask = parse_names<std::uint16_t>(
          w["months"], join(wpath, "months"),
          {"jan", "feb", "mar", "apr", "may", "jun", "jul", "aug", "sep", "oct", "nov", "dec"});
    }
  }
}

AutoAuxiliaryConfig parse_auto(const YAML::Node& node, const std::string& path) {
  check_keys(node, path, {"window", "enable_after_wrong", "candidates"});
  AutoAuxiliaryConfig a;
  a.window = read_count(node, "window", path, a.window, 1);
  a.enable_after_wrong = read_count(node, "enable_after_wrong", path, a.enable_after_wrong, 1);
  if (const YAML::Node list = node["candidates"]) {
    const std::string lpath = join(path, "candidates");
    if (!list.IsSequence()) fail(lpath, "must be a list");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string cpath = lpath + "[" + std::to_string(i) + "]";
      check_keys(list[i], cpath, {"criterion", "latest_n", "window"});
      if (!list[i]["criterion"]) fail(join(cpath, "criterion"), "missing");
      AuxiliaryCriterion c;
      parse_criterion(list[i], cpath, c);
      a.candidates.push_back(c);
    }
  }
  return a;
}

AuxiliarySetting parse_auxiliary(const YAML::Node& node, const std::string& path) {
  check_keys(node, path, {"mode", "enabled", "criterion", "latest_n", "window", "auto"});
  AuxiliarySetting s;
  std::string mode;
  if (read(node, "mode", path, mode, "manual or auto")) {
    try {
      s.mode = parse_auxiliary_mode(mode);
    } catch (const std::invalid_argument& e) {
      fail(join(path, "mode"), e.what());
    }
  }
  if (s.mode == AuxiliaryMode::Auto) {
    for (const char* key : {"enabled", "criterion", "latest_n", "window"}) {
      if (node[key]) {
        fail(join(path, key), "not used with mode auto (the automatic mechanism chooses among "
                              "auto.candidates)");
      }
    }
    if (const YAML::Node a = node["auto"]) s.automatic = parse_auto(a, join(path, "auto"));
    return s;
  }
  if (node["auto"]) fail(join(path, "auto"), "only used with mode auto");
  read(node, "enabled", path, s.enabled, "true or false");
  parse_criterion(node, path, s.criterion);
  if (s.enabled && s.criterion.kind == CriterionKind::None) {
    // "none" is the mechanism off: with enabled true it is a contradiction, not a default.
    fail(join(path, "criterion"),
         std::string(node["criterion"] ? "is none" : "is missing (none)") +
             " while enabled is true; give latest_n, all or time_window, or set enabled: "
             "false to turn the mechanism off");
  }
  return s;
}

bool valid_log_level(const std::string& level) {
  return level == "trace" || level == "debug" || level == "info" || level == "warn" ||
         level == "error";
}

}  // namespace

TmoPolicy parse_tmo_policy(const std::string& name) {
  if (name == "fixed") return TmoPolicy::Fixed;
  if (name == "observed") return TmoPolicy::Observed;
  throw std::invalid_argument("must be fixed or observed, got '" + name + "'");
}

namespace {
ServiceConfig parse_checked(const std::string& yaml_text, const std::string& base_dir);
}  // namespace

ServiceConfig parse_service_config(const std::string& yaml_text, const std::string& base_dir) {
  try {
    return parse_checked(yaml_text, base_dir);
  } catch (const YAML::Exception& e) {
    // A value of a shape no field check foresaw: an error with its place, never an abort.
    fail("config", "malformed value at line " + std::to_string(e.mark.line + 1) + ", column " +
                       std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

namespace {

ServiceConfig parse_checked(const std::string& yaml_text, const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    fail("config", std::string("not valid YAML: ") + e.what());
  }
  if (const std::optional<DuplicateKey> twice = find_duplicate_key(root)) {
    throw std::invalid_argument(twice->message());
  }
  ServiceConfig c;
  c.database.application_name = "punctual-service";
  c.dds.name = "punctual-service";
  if (!root || root.IsNull()) return c;
  check_keys(root, "",
             {"database", "store", "dds", "prediction", "probability", "early_warning",
              "matching", "plausibility", "environments", "logging", "engine", "commands",
              "metrics", "service"});

  if (const YAML::Node db = root["database"]) {
    check_keys(db, "database",
               {"conninfo", "connect_timeout_s", "application_name", "start_wait_s"});
    read(db, "start_wait_s", "database", c.database_start_wait_s, "a number of seconds");
    read(db, "conninfo", "database", c.database.conninfo, "a string");
    read(db, "connect_timeout_s", "database", c.database.connect_timeout_s, "an integer");
    read(db, "application_name", "database", c.database.application_name, "a string");
  }
  if (const YAML::Node sv = root["service"]) {
    check_keys(sv, "service", {"standby"});
    read(sv, "standby", "service", c.standby, "true or false");
  }
  if (const YAML::Node st = root["store"]) {
    check_keys(st, "store",
               {"write_behind", "journal_dir", "remembered_tasks", "max_queued", "batch_max",
                "retention_days", "retention_interval_s", "retention_detach",
                "auxiliary_retention_days", "auxiliary_max_per_trip"});
    int days = 0;
    if (read(st, "retention_days", "store", days, "a number of days")) c.retention_days = days;
    int aux_days = 0;
    if (read(st, "auxiliary_retention_days", "store", aux_days, "a number of days")) {
      c.auxiliary_retention_days = aux_days;
    }
    long long per_trip = 0;
    if (read(st, "auxiliary_max_per_trip", "store", per_trip, "a count of records")) {
      c.auxiliary_max_per_trip = per_trip;
    }
    read(st, "retention_interval_s", "store", c.retention_interval_s, "a number of seconds");
    read(st, "retention_detach", "store", c.retention_detach, "true or false");
    read(st, "write_behind", "store", c.write_behind, "true or false");
    if (read(st, "journal_dir", "store", c.journal.journal_dir, "a path")) {
      c.journal.journal_dir = resolve(c.journal.journal_dir, base_dir);
    }
    read(st, "remembered_tasks", "store", c.journal.remembered_tasks, "a count");
    read(st, "max_queued", "store", c.journal.max_queued, "a count");
    read(st, "batch_max", "store", c.journal.batch_max, "a count");
  }
  if (const YAML::Node d = root["dds"]) {
    check_keys(d, "dds",
               {"domain_id", "profiles_file", "participant_profile", "partition", "name",
                "delivery", "security", "environments", "discovery"});
    read(d, "domain_id", "dds", c.dds.domain_id, "an integer");
    if (read(d, "profiles_file", "dds", c.dds.profiles_file, "a path")) {
      c.dds.profiles_file = resolve(c.dds.profiles_file, base_dir);
    }
    read(d, "participant_profile", "dds", c.dds.participant_profile, "a profile name");
    read(d, "partition", "dds", c.dds.partition, "a string");
    read(d, "name", "dds", c.dds.name, "a string");
    read_list(d, "environments", "dds", c.dds.environments);
    read_list(d, "discovery", "dds", c.dds.discovery);
    if (const YAML::Node sec = d["security"]) {
      // A make-pki.sh directory and this participant's identity in it, or each path.
      check_keys(sec, "dds.security",
                 {"directory", "identity", "identity_ca", "identity_certificate", "private_key",
                  "permissions_ca", "governance", "permissions"});
      DdsSecurityConfig s;
      s.identity = "service";
      read(sec, "identity", "dds.security", s.identity, "a participant name in the directory");
      const std::pair<const char*, std::string*> paths[] = {
          {"directory", &s.directory},
          {"identity_ca", &s.identity_ca},
          {"identity_certificate", &s.identity_certificate},
          {"private_key", &s.private_key},
          {"permissions_ca", &s.permissions_ca},
          {"governance", &s.governance},
          {"permissions", &s.permissions}};
      for (const auto& [key, field] : paths) {
        if (read(sec, key, "dds.security", *field, "a path")) *field = resolve(*field, base_dir);
      }
      c.dds.security = s;
    }
    std::string delivery;
    if (read(d, "delivery", "dds", delivery, "dispatch_thread or inline")) {
      if (delivery == "dispatch_thread") {
        c.delivery = DeliveryMode::DispatchThread;
      } else if (delivery == "inline") {
        c.delivery = DeliveryMode::Inline;
      } else {
        fail("dds.delivery", "must be dispatch_thread or inline, got '" + delivery + "'");
      }
    }
  }
  if (const YAML::Node p = root["prediction"]) {
    check_keys(p, "prediction",
               {"min_history", "tmo_policy", "tmo_per_moving_obstacle_s", "predictor",
                "history_read"});
    c.engine.prediction.min_history =
        read_count(p, "min_history", "prediction", c.engine.prediction.min_history, 1);
    std::string policy;
    if (read(p, "tmo_policy", "prediction", policy, "fixed or observed")) {
      try {
        c.engine.prediction.tmo_policy = parse_tmo_policy(policy);
      } catch (const std::invalid_argument& e) {
        fail("prediction.tmo_policy", e.what());
      }
    }
    read(p, "tmo_per_moving_obstacle_s", "prediction",
         c.engine.prediction.tmo_per_moving_obstacle_s, "a number of seconds");
    std::string predictor;
    if (read(p, "predictor", "prediction", predictor, "paper or probability")) {
      try {
        c.engine.predictor = parse_predictor_kind(predictor);
      } catch (const std::invalid_argument&) {
        fail("prediction.predictor", "must be paper or probability, got '" + predictor + "'");
      }
    }
    std::string history_read;
    if (read(p, "history_read", "prediction", history_read, "task_start or goal")) {
      try {
        c.engine.history_read = parse_history_read(history_read);
      } catch (const std::invalid_argument&) {
        fail("prediction.history_read", "must be task_start or goal, got '" + history_read + "'");
      }
    }
  }
  if (const YAML::Node pr = root["probability"]) {
    check_keys(pr, "probability",
               {"risk_threshold", "min_sigma_s", "obstacle_sigma_s", "condition_on_outbound",
                "condition_on_velocity"});
    ProbabilityConfig& q = c.engine.probability;
    read(pr, "risk_threshold", "probability", q.risk_threshold, "a probability in (0, 1)");
    read(pr, "min_sigma_s", "probability", q.min_sigma_s, "a number of seconds");
    read(pr, "obstacle_sigma_s", "probability", q.obstacle_sigma_s, "a number of seconds");
    read(pr, "condition_on_outbound", "probability", q.condition_on_outbound, "true or false");
    read(pr, "condition_on_velocity", "probability", q.condition_on_velocity, "true or false");
  }
  if (const YAML::Node ew = root["early_warning"]) {
    check_keys(ew, "early_warning", {"enabled", "risk_threshold", "min_interval_s"});
    EarlyWarningConfig& w = c.engine.early_warning;
    read(ew, "enabled", "early_warning", w.enabled, "true or false");
    read(ew, "risk_threshold", "early_warning", w.risk_threshold, "a probability in (0, 1)");
    read(ew, "min_interval_s", "early_warning", w.min_interval_s, "a number of seconds");
  }
  if (const YAML::Node m = root["matching"]) {
    check_keys(m, "matching", {"tolerance_m"});
    read(m, "tolerance_m", "matching", c.engine.matching.tolerance_m, "a number of metres");
  }
  if (const YAML::Node pl = root["plausibility"]) {
    check_keys(pl, "plausibility",
               {"max_time_s", "max_abs_coordinate_m", "max_speed_mps", "max_obstacle_count"});
    PlausibilityBounds& b = c.engine.plausibility;
    read(pl, "max_time_s", "plausibility", b.max_time_s, "a number of seconds");
    read(pl, "max_abs_coordinate_m", "plausibility", b.max_abs_coordinate_m, "a number of metres");
    read(pl, "max_speed_mps", "plausibility", b.max_speed_mps, "a number of m/s");
    read(pl, "max_obstacle_count", "plausibility", b.max_obstacle_count, "a whole number");
  }
  if (const YAML::Node l = root["logging"]) {
    check_keys(l, "logging", {"level"});
    read(l, "level", "logging", c.log_level, "a level name");
  }
  if (const YAML::Node e = root["engine"]) {
    check_keys(e, "engine",
               {"max_string_length", "remembered_tasks", "held_events", "replaced_grace_s",
                "resumed_goal_grace_s", "accept_unknown_environments", "summary_min_interval_s",
                "rejection_log_per_s"});
    c.engine.max_string_length =
        read_count(e, "max_string_length", "engine", c.engine.max_string_length, 1);
    c.engine.remembered_tasks =
        read_count(e, "remembered_tasks", "engine", c.engine.remembered_tasks, 1);
    c.engine.held_events = read_count(e, "held_events", "engine", c.engine.held_events, 0);
    read(e, "replaced_grace_s", "engine", c.engine.replaced_grace_s, "a number of seconds");
    read(e, "resumed_goal_grace_s", "engine", c.engine.resumed_goal_grace_s,
         "a number of seconds");
    read(e, "accept_unknown_environments", "engine", c.engine.accept_unknown_environments,
         "true or false");
    read(e, "summary_min_interval_s", "engine", c.engine.summary_min_interval_s,
         "a number of seconds");
    c.engine.rejection_log_per_s =
        read_count(e, "rejection_log_per_s", "engine", c.engine.rejection_log_per_s, 1);
  }
  if (const YAML::Node mx = root["metrics"]) {
    check_keys(mx, "metrics", {"listen"});
    read(mx, "listen", "metrics", c.metrics_listen, "HOST:PORT");
  }
  if (const YAML::Node cm = root["commands"]) {
    check_keys(cm, "commands", {"enabled"});
    read(cm, "enabled", "commands", c.commands_enabled, "true or false");
  }
  if (const YAML::Node envs = root["environments"]) {
    if (!envs.IsSequence()) fail("environments", "must be a list");
    for (std::size_t i = 0; i < envs.size(); ++i) {
      const std::string path = "environments[" + std::to_string(i) + "]";
      const YAML::Node n = envs[i];
      check_keys(n, path,
                 {"id", "time_zone", "history_capacity", "history_capacity_scope", "auxiliary"});
      Environment env;
      if (!read(n, "id", path, env.id, "a string")) fail(join(path, "id"), "missing");
      read(n, "time_zone", path, env.time_zone, "an IANA time zone name");
      read(n, "history_capacity", path, env.history_capacity, "an integer");
      std::string scope;
      if (read(n, "history_capacity_scope", path, scope, "environment or route")) {
        try {
          env.history_capacity_scope = parse_history_capacity_scope(scope);
        } catch (const std::invalid_argument& e) {
          fail(join(path, "history_capacity_scope"), e.what());
        }
      }
      if (const YAML::Node a = n["auxiliary"]) {
        c.engine.auxiliary[env.id] = parse_auxiliary(a, join(path, "auxiliary"));
      }
      c.environments.push_back(env);
    }
  }
  return c;
}

}  // namespace

ServiceConfig load_service_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail("--config", "cannot read '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  try {
    return parse_service_config(text.str(), dir);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

void apply_overrides(ServiceConfig& c, const ConfigOverrides& o) {
  if (o.database) c.database.conninfo = *o.database;
  if (o.journal_dir) c.journal.journal_dir = *o.journal_dir;
  if (o.database_start_wait_s) c.database_start_wait_s = *o.database_start_wait_s;
  if (o.domain_id) c.dds.domain_id = *o.domain_id;
  if (o.qos_profiles) c.dds.profiles_file = *o.qos_profiles;
  if (o.participant_profile) c.dds.participant_profile = *o.participant_profile;
  if (o.partition) c.dds.partition = *o.partition;
  if (o.environments) {
    c.dds.environments = split_list(*o.environments);
    if (c.dds.environments.empty()) fail("--environments", "needs at least one environment id");
  }
  if (o.discovery) {
    c.dds.discovery = split_list(*o.discovery);
    if (c.dds.discovery.empty()) fail("--discovery", "needs at least one server locator");
  }
  if (o.security_dir) {
    const std::string identity = o.security_identity ? *o.security_identity
                                 : c.dds.security    ? c.dds.security->identity
                                                     : std::string("service");
    c.dds.security = security_from_directory(*o.security_dir, identity);
  } else if (o.security_identity) {
    if (!c.dds.security) fail("--security-identity", "needs --security-dir or dds.security in the configuration");
    c.dds.security->identity = *o.security_identity;
  }
  if (o.min_history) {
    if (*o.min_history < 1) fail("--min-history", "must be >= 1");
    c.engine.prediction.min_history = static_cast<std::size_t>(*o.min_history);
  }
  if (o.tolerance_m) c.engine.matching.tolerance_m = *o.tolerance_m;
  if (o.tmo_policy) {
    try {
      c.engine.prediction.tmo_policy = parse_tmo_policy(*o.tmo_policy);
    } catch (const std::invalid_argument& e) {
      fail("--tmo-policy", e.what());
    }
  }
  if (o.tmo_per_moving_obstacle_s) {
    c.engine.prediction.tmo_per_moving_obstacle_s = *o.tmo_per_moving_obstacle_s;
  }
  if (o.log_level) c.log_level = *o.log_level;
  if (o.predictor) {
    try {
      c.engine.predictor = parse_predictor_kind(*o.predictor);
    } catch (const std::invalid_argument&) {
      fail("--predictor", "must be paper or probability, got '" + *o.predictor + "'");
    }
  }
  if (o.risk_threshold) c.engine.probability.risk_threshold = *o.risk_threshold;
  if (o.early_warning) c.engine.early_warning.enabled = *o.early_warning;
  if (o.early_warning_threshold) {
    c.engine.early_warning.risk_threshold = *o.early_warning_threshold;
  }
  if (o.metrics_listen) c.metrics_listen = *o.metrics_listen;
  if (o.standby) c.standby = *o.standby;
}

namespace {

// store.auxiliary_max_per_trip keeps K records per trip: a latest N criterion with N > K
// would quietly see only K, so a configuration that asks for more is refused.
void validate_auxiliary_cap(const ServiceConfig& c, std::int64_t cap) {
  if (cap < 1 || cap > 2147483647) {
    fail("store.auxiliary_max_per_trip",
         "must be within 1..2147483647 (records), got " + std::to_string(cap));
  }
  const auto check = [cap](const AuxiliaryCriterion& criterion, const std::string& field) {
    if (criterion.kind == CriterionKind::LatestN && criterion.latest_n > cap) {
      fail(field, "latest_n " + std::to_string(criterion.latest_n) +
                      " needs more records than store.auxiliary_max_per_trip keeps per trip (" +
                      std::to_string(cap) + "): raise the cap to at least " +
                      std::to_string(criterion.latest_n) + " or lower latest_n");
    }
  };
  for (const auto& [id, setting] : c.engine.auxiliary) {
    const std::string path = "environments." + id + ".auxiliary";
    if (setting.mode != AuxiliaryMode::Auto) {
      check(setting.criterion, path + ".latest_n");
      continue;
    }
    if (setting.automatic.candidates.empty()) {
      AuxiliaryCriterion latest;  // the automatic mechanism's default candidate
      latest.kind = CriterionKind::LatestN;
      latest.latest_n = 5;
      check(latest, path + ".auto.candidates (none listed: latest_n 5 and all)");
    }
    for (std::size_t i = 0; i < setting.automatic.candidates.size(); ++i) {
      check(setting.automatic.candidates[i],
            path + ".auto.candidates[" + std::to_string(i) + "].latest_n");
    }
  }
}

}  // namespace

std::string journal_dir_for(const ServiceConfig& c) {
  if (!c.journal.journal_dir.empty()) return c.journal.journal_dir;
  const char* state = std::getenv("STATE_DIRECTORY");
  const std::string root = state != nullptr && *state != '\0' ? state : "/var/tmp";
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a of the conninfo
  for (unsigned char ch : c.database.conninfo) h = (h ^ ch) * 1099511628211ULL;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  // Sharded instances on one database each keep their own journal.
  std::vector<std::string> shards = c.dds.environments;
  std::sort(shards.begin(), shards.end());
  std::string suffix;
  for (const std::string& e : shards) suffix += (suffix.empty() ? "-env-" : "+") + e;
  return root + "/punctual-journal/" + c.database.application_name + "-" + hex + suffix;
}

void validate_config(const ServiceConfig& c) {
  if (c.database.connect_timeout_s < 1) fail("database.connect_timeout_s", "must be >= 1");
  if (!std::isfinite(c.database_start_wait_s) || c.database_start_wait_s < 0.0) {
    fail("database.start_wait_s", "must be finite and >= 0");
  }
  if (c.retention_days && *c.retention_days < 1) {
    fail("store.retention_days", "must be >= 1 (days), got " + std::to_string(*c.retention_days));
  }
  if (!std::isfinite(c.retention_interval_s) || c.retention_interval_s < 1.0) {
    fail("store.retention_interval_s", "must be finite and >= 1 (seconds)");
  }
  if (c.auxiliary_retention_days && *c.auxiliary_retention_days < 1) {
    fail("store.auxiliary_retention_days",
         "must be >= 1 (days), got " + std::to_string(*c.auxiliary_retention_days));
  }
  if (c.auxiliary_max_per_trip) validate_auxiliary_cap(c, *c.auxiliary_max_per_trip);
  if (c.write_behind) {
    try {
      WriteBehindConfig journal = c.journal;
      journal.journal_dir = journal_dir_for(c);
      validate_config(journal);
    } catch (const std::invalid_argument& e) {
      fail("store", e.what());
    }
  }
  if (c.database.application_name.empty()) {
    fail("database.application_name", "must not be empty");
  }
  validate_config(c.database);
  validate_config(c.dds);
  for (const std::string& e : c.dds.environments) {
    if (e == kAllEnvironments) {
      fail("dds.environments", "a service owns named environments; '*' (every environment) "
                               "is for readers such as the dashboard and the monitor");
    }
  }
  if (!c.dds.profiles_file.empty() && !std::ifstream(c.dds.profiles_file)) {
    fail("dds.profiles_file", "cannot read '" + c.dds.profiles_file + "'");
  }
  validate_config(c.engine.prediction);  // names its fields "prediction.*"
  validate_rule(c.engine.matching);      // names its field "matching.tolerance_m"
  validate_probability_config(c.engine.probability);  // names "probability.*"
  validate_early_warning(c.engine.early_warning);     // names "early_warning.*"
  validate_bounds(c.engine.plausibility, "plausibility.");
  if (c.engine.predictor == PredictorKind::MissProbability &&
      c.engine.prediction.min_history < 2) {
    fail("prediction.min_history",
         "must be >= 2 with prediction.predictor probability (P(miss) needs the spread of "
         "at least 2 records)");
  }
  std::set<std::string> ids;
  for (std::size_t i = 0; i < c.environments.size(); ++i) {
    const Environment& env = c.environments[i];
    const std::string path = "environments[" + std::to_string(i) + "]";
    if (env.id.empty()) fail(path + ".id", "must not be empty");
    if (env.id.size() > c.engine.max_string_length) {
      fail(path + ".id", "is longer than " + std::to_string(c.engine.max_string_length));
    }
    if (!ids.insert(env.id).second) fail(path + ".id", "'" + env.id + "' is listed twice");
    try {
      to_local_time(0.0, env.time_zone);
    } catch (const std::invalid_argument& e) {
      fail(path + ".time_zone", e.what());
    }
    if (env.history_capacity < 1) fail(path + ".history_capacity", "must be >= 1");
  }
  for (const auto& [id, setting] : c.engine.auxiliary) {
    validate_setting(setting, "environments." + id + ".auxiliary");
  }
  validate_config(c.engine);
  if (!c.metrics_listen.empty()) {
    try {
      parse_listen_address(c.metrics_listen);
    } catch (const std::invalid_argument& e) {
      fail("metrics.listen", e.what());
    }
  }
  if (c.standby && c.environments.empty() && c.dds.environments.empty()) {
    fail("service.standby", "needs the environments it stands by for (environments: ... or "
                            "dds.environments): "
                            "leadership is taken per environment");
  }
  if (!valid_log_level(c.log_level)) {
    fail("logging.level", "must be trace, debug, info, warn or error, got '" + c.log_level + "'");
  }
}

void check_startable(const ServiceConfig& c) {
  validate_config(c);  // with the conninfo's syntax (validate_config(PgStoreConfig))
  if (c.write_behind) {
    // The journal's folder as the write-behind store makes it: the nearest existing part of
    // the path must be a folder this process may write in.
    namespace fs = std::filesystem;
    const std::string dir = journal_dir_for(c);
    fs::path probe = dir;
    std::error_code ec;
    while (!probe.empty() && !fs::exists(probe, ec)) probe = probe.parent_path();
    if (probe.empty()) probe = ".";
    if (!fs::is_directory(probe, ec)) {
      fail("store.journal_dir", "'" + probe.string() + "' is not a folder (journal '" + dir + "')");
    }
    if (::access(probe.c_str(), W_OK | X_OK) != 0) {
      fail("store.journal_dir", "'" + probe.string() + "' is not writable (journal '" + dir + "')");
    }
  }
  try {
    check_profiles(c.dds);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(e.what());
  }
}

CommandLine parse_command_line(int argc, const char* const* argv) {
  CLI::App app{"punctual-service: predicts whether warehouse robots will miss their task "
               "deadlines, from the history of earlier runs of the same route."};
  // Each flag's variable starts at the built-in default, so that --help shows it.
  const ServiceConfig d = parse_service_config("");
  std::string config_file;
  std::string database = d.database.conninfo, qos = d.dds.profiles_file,
              profile = d.dds.participant_profile, partition = d.dds.partition,
              policy = d.engine.prediction.tmo_policy == TmoPolicy::Fixed ? "fixed" : "observed",
              level = d.log_level, journal_dir = d.journal.journal_dir;
  int domain = d.dds.domain_id;
  long long min_history = static_cast<long long>(d.engine.prediction.min_history);
  double tolerance = d.engine.matching.tolerance_m,
         tmo_each = d.engine.prediction.tmo_per_moving_obstacle_s;
  std::string predictor = to_string(d.engine.predictor);
  double risk = d.engine.probability.risk_threshold,
         warning_risk = d.engine.early_warning.risk_threshold;
  bool early_warning = d.engine.early_warning.enabled;
  bool check = false;
  app.add_option("-c,--config", config_file, "YAML configuration (see deploy/service.yaml)");
  auto* o_db = app.add_option("--database", database,
                              "libpq connection string; empty: PG* environment variables");
  auto* o_journal = app.add_option(
      "--journal-dir", journal_dir,
      "write-behind journal directory (store.journal_dir); one service per directory");
  double start_wait = d.database_start_wait_s;
  auto* o_start_wait = app.add_option(
      "--database-start-wait", start_wait,
      "seconds to wait for PostgreSQL at start (database.start_wait_s)");
  auto* o_domain = app.add_option("--domain", domain, "DDS domain id (0..232)");
  auto* o_qos = app.add_option("--qos-profiles", qos, "Fast DDS QoS profiles XML file");
  auto* o_profile = app.add_option("--participant-profile", profile,
                                   "participant profile in that file");
  auto* o_partition = app.add_option("--partition", partition, "DDS partition of all topics");
  std::string environments, discovery;
  auto* o_environments = app.add_option(
      "--environments", environments,
      "environments this instance owns, comma-separated (dds.environments): it reads and "
      "publishes only in their partitions <partition>/env/<id>");
  auto* o_discovery = app.add_option(
      "--discovery", discovery,
      "Fast DDS discovery servers, comma-separated udp://IPv4:PORT or udp://[IPv6]:PORT "
      "(dds.discovery); server i is `fastdds discovery -i i`");
  std::string security_dir, security_identity;
  auto* o_sec_dir = app.add_option("--security-dir", security_dir,
                                   "DDS Security: a deploy/security/make-pki.sh directory");
  auto* o_sec_id = app.add_option("--security-identity", security_identity,
                                  "DDS Security: this participant's name in it (default service)");
  auto* o_min = app.add_option("--min-history", min_history,
                               "matching records needed for PREDICTION mode");
  auto* o_tol = app.add_option("--tolerance", tolerance,
                               "station matching tolerance for unnamed stations, metres");
  auto* o_policy = app.add_option("--tmo-policy", policy, "TMO reserve: fixed or observed");
  auto* o_each = app.add_option("--tmo-per-moving", tmo_each,
                                "fixed TMO reserve per moving obstacle, seconds");
  auto* o_level = app.add_option("--log-level", level, "trace, debug, info, warn or error");
  auto* o_predictor = app.add_option("--predictor", predictor,
                                     "who decides the verdict: paper (the formula) or probability");
  auto* o_risk = app.add_option("--risk-threshold", risk,
                                "probability predictor: MISS when P(miss) >= this, in (0, 1)");
  auto* o_warning = app.add_flag("--early-warning,!--no-early-warning", early_warning,
                                 "publish early warnings while tasks run (or not)");
  auto* o_warning_risk = app.add_option("--early-warning-threshold", warning_risk,
                                        "early warning: warning when P(miss) >= this, in (0, 1)");
  std::string metrics_listen;
  auto* o_metrics = app.add_option(
      "--metrics-listen", metrics_listen,
      "HOST:PORT for /metrics, /livez and /readyz (metrics.listen; empty: off), e.g. "
      "127.0.0.1:9464");
  bool standby = d.standby;
  auto* o_standby = app.add_flag(
      "--standby", standby,
      "start as the hot standby of the instance leading the same environments, and take over "
      "when it dies (service.standby)");
  app.add_flag("--check-config", check,
               "run every check of the start short of connecting to PostgreSQL and DDS, and "
               "exit (0: it would start)");
  for (CLI::Option* o : {o_db, o_journal, o_start_wait, o_domain, o_qos, o_profile, o_partition,
                         o_min, o_tol, o_policy, o_each, o_level, o_predictor, o_risk,
                         o_warning_risk}) {
    o->capture_default_str();
  }

  CommandLine result;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    result.exit_code = app.exit(e);
    return result;
  }
  try {
    ServiceConfig config = config_file.empty() ? parse_service_config("")
                                               : load_service_config(config_file);
    ConfigOverrides o;
    if (o_db->count() > 0) o.database = database;
    if (o_journal->count() > 0) o.journal_dir = journal_dir;
    if (o_start_wait->count() > 0) o.database_start_wait_s = start_wait;
    if (o_domain->count() > 0) o.domain_id = domain;
    if (o_qos->count() > 0) o.qos_profiles = qos;
    if (o_profile->count() > 0) o.participant_profile = profile;
    if (o_partition->count() > 0) o.partition = partition;
    if (o_environments->count() > 0) o.environments = environments;
    if (o_discovery->count() > 0) o.discovery = discovery;
    if (o_sec_dir->count() > 0) o.security_dir = security_dir;
    if (o_sec_id->count() > 0) o.security_identity = security_identity;
    if (o_min->count() > 0) o.min_history = min_history;
    if (o_tol->count() > 0) o.tolerance_m = tolerance;
    if (o_policy->count() > 0) o.tmo_policy = policy;
    if (o_each->count() > 0) o.tmo_per_moving_obstacle_s = tmo_each;
    if (o_level->count() > 0) o.log_level = level;
    if (o_predictor->count() > 0) o.predictor = predictor;
    if (o_risk->count() > 0) o.risk_threshold = risk;
    if (o_warning->count() > 0) o.early_warning = early_warning;
    if (o_warning_risk->count() > 0) o.early_warning_threshold = warning_risk;
    if (o_metrics->count() > 0) o.metrics_listen = metrics_listen;
    if (o_standby->count() > 0) o.standby = standby;
    apply_overrides(config, o);
    if (check) {
      check_startable(config);
    } else {
      validate_config(config);
    }
    result.config = std::move(config);
    result.check_only = check;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "punctual-service: configuration error: %s\n", e.what());
    result.exit_code = 2;
  }
  return result;
}

}  // namespace punctual
