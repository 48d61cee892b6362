#include <punctual/engine/EngineConfig.hpp>

#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace punctual {

const char* to_string(AuxiliaryMode mode) {
  switch (mode) {
    case AuxiliaryMode::Manual: return "manual";
    case AuxiliaryMode::Auto: return "auto";
  }
  return "invalid";
}

const char* to_string(HistoryRead read) {
  switch (read) {
    case HistoryRead::TaskStart: return "task_start";
    case HistoryRead::Goal: return "goal";
  }
  return "invalid";
}

HistoryRead parse_history_read(const std::string& name) {
  if (name == "task_start") return HistoryRead::TaskStart;
  if (name == "goal") return HistoryRead::Goal;
  throw std::invalid_argument("must be task_start or goal, got '" + name + "'");
}

AuxiliaryMode parse_auxiliary_mode(const std::string& name) {
  if (name == "manual") return AuxiliaryMode::Manual;
  if (name == "auto") return AuxiliaryMode::Auto;
  throw std::invalid_argument("must be manual or auto, got '" + name + "'");
}

void validate_setting(const AuxiliarySetting& setting, const std::string& field) {
  if (setting.mode == AuxiliaryMode::Auto) {
    if (setting.enabled) {
      throw std::invalid_argument(field +
                                  ".enabled: must be false in auto mode (the automatic "
                                  "mechanism turns it on and off)");
    }
    const AutoAuxiliaryConfig& a = setting.automatic;
    if (a.window < 1) throw std::invalid_argument(field + ".auto.window: must be >= 1");
    if (a.enable_after_wrong < 1) {
      throw std::invalid_argument(field + ".auto.enable_after_wrong: must be >= 1");
    }
    if (a.enable_after_wrong > a.window) {
      throw std::invalid_argument(
          field + ".auto.enable_after_wrong: must be <= auto.window (" +
          std::to_string(a.window) + "), or the mechanism could never turn on");
    }
    for (std::size_t i = 0; i < a.candidates.size(); ++i) {
      const std::string path = field + ".auto.candidates[" + std::to_string(i) + "]";
      if (a.candidates[i].kind == CriterionKind::None) {
        throw std::invalid_argument(path + ".criterion: must not be none");
      }
      try {
        validate_criterion(a.candidates[i]);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(path + ": " + e.what());
      }
    }
    try {
      validate_auto_config(a);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(field + ".auto: " + e.what());
    }
    return;
  }
  if (setting.mode != AuxiliaryMode::Manual) {
    throw std::invalid_argument(field + ".mode: unknown value " +
                                std::to_string(static_cast<int>(setting.mode)));
  }
  if (setting.enabled && setting.criterion.kind == CriterionKind::None) {
    throw std::invalid_argument(field + ".criterion.kind: must not be none when enabled");
  }
  // Every field, whichever the kind and whether enabled or not: a setting that is off now
  // must not fail when it is turned on.
  for (CriterionKind kind : {CriterionKind::LatestN, CriterionKind::TimeWindow}) {
    AuxiliaryCriterion each = setting.criterion;
    each.kind = kind;
    try {
      validate_criterion(each);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(field + ".criterion: " + e.what());
    }
  }
}

void validate_early_warning(const EarlyWarningConfig& config, const std::string& prefix) {
  if (!(config.risk_threshold > 0.0 && config.risk_threshold < 1.0)) {
    throw std::invalid_argument(prefix + "early_warning.risk_threshold: must be in (0, 1), got " +
                                fmt::format("{}", config.risk_threshold));
  }
  if (!std::isfinite(config.min_interval_s) || config.min_interval_s < 0.0) {
    throw std::invalid_argument(prefix + "early_warning.min_interval_s: must be finite and "
                                         ">= 0, got " +
                                fmt::format("{}", config.min_interval_s));
  }
}

namespace {

// A duration setting: finite and >= 0, or an error naming it.
void check_seconds(const char* name, double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) {
    throw std::invalid_argument(std::string(name) + ": must be finite and >= 0, got " +
                                fmt::format("{}", seconds));
  }
}

}  // namespace

void validate_config(const EngineConfig& config) {
  try {
    validate_config(config.prediction);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("engine.prediction: ") + e.what());
  }
  if (config.predictor != PredictorKind::PaperFormula &&
      config.predictor != PredictorKind::MissProbability) {
    throw std::invalid_argument("engine.predictor: unknown value " +
                                std::to_string(static_cast<int>(config.predictor)));
  }
  try {
    validate_probability_config(config.probability);  // names "probability.<field>"
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("engine.") + e.what());
  }
  if (config.predictor == PredictorKind::MissProbability && config.prediction.min_history < 2) {
    throw std::invalid_argument(
        "engine.prediction.min_history: must be >= 2 with the probability predictor (P(miss) "
        "needs the spread of at least 2 records)");
  }
  validate_early_warning(config.early_warning, "engine.");
  try {
    validate_rule(config.matching);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("engine.matching: ") + e.what());
  }
  for (const auto& [environment, setting] : config.auxiliary) {
    if (environment.empty()) {
      throw std::invalid_argument("engine.auxiliary: environment id must not be empty");
    }
    validate_setting(setting, "engine.auxiliary." + environment);
  }
  validate_bounds(config.plausibility, "engine.plausibility.");
  if (config.max_string_length == 0 || config.max_string_length > kWireStringBound) {
    throw std::invalid_argument("engine.max_string_length: must be within 1.." +
                                std::to_string(kWireStringBound) +
                                " (the wire limit of ids, idl/README.md), got " +
                                std::to_string(config.max_string_length));
  }
  if (config.remembered_tasks == 0) {
    throw std::invalid_argument("engine.remembered_tasks: must be >= 1");
  }
  check_seconds("engine.replaced_grace_s", config.replaced_grace_s);
  check_seconds("engine.resumed_goal_grace_s", config.resumed_goal_grace_s);
  check_seconds("engine.summary_min_interval_s", config.summary_min_interval_s);
  if (config.rejection_log_per_s == 0) {
    throw std::invalid_argument("engine.rejection_log_per_s: must be >= 1");
  }
}

}  // namespace punctual
