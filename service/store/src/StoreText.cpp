#include "StoreText.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>

#include <punctual/core/Predictors.hpp>

#include "JsonWriter.hpp"

namespace punctual::store_detail {

std::string format_double(double value) {
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  if (ec != std::errc()) throw std::runtime_error("cannot format a double");
  return std::string(buffer, end);
}

std::string format_int(std::int64_t value) { return std::to_string(value); }

double parse_double(const char* text) {
  double value = 0.0;
  const char* end = text + std::strlen(text);
  const auto [ptr, ec] = std::from_chars(text, end, value);
  if (ec != std::errc() || ptr != end) {
    throw std::runtime_error(std::string("not a number: '") + text + "'");
  }
  return value;
}

std::int64_t parse_int(const char* text) {
  std::int64_t value = 0;
  const char* end = text + std::strlen(text);
  const auto [ptr, ec] = std::from_chars(text, end, value);
  if (ec != std::errc() || ptr != end) {
    throw std::runtime_error(std::string("not an integer: '") + text + "'");
  }
  return value;
}

std::string format_points(const std::vector<Point>& points) {
  std::string text = "{";
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i > 0) text += ',';
    text += format_double(points[i].x_m);
    text += ',';
    text += format_double(points[i].y_m);
  }
  text += '}';
  return text;
}

std::vector<Point> parse_points(const char* text) {
  const std::size_t length = std::strlen(text);
  if (length < 2 || text[0] != '{' || text[length - 1] != '}') {
    throw std::runtime_error(std::string("not a float8[] literal: '") + text + "'");
  }
  std::vector<double> values;
  std::string item;
  for (std::size_t i = 1; i + 1 < length; ++i) {
    if (text[i] == ',') {
      values.push_back(parse_double(item.c_str()));
      item.clear();
    } else {
      item += text[i];
    }
  }
  if (!item.empty()) values.push_back(parse_double(item.c_str()));
  if (values.size() % 2 != 0) {
    throw std::runtime_error(std::string("odd number of coordinates: '") + text + "'");
  }
  std::vector<Point> points(values.size() / 2);
  for (std::size_t i = 0; i < points.size(); ++i) {
    points[i].x_m = values[2 * i];
    points[i].y_m = values[2 * i + 1];
  }
  return points;
}

std::int64_t to_micros(double epoch_s) {
  return static_cast<std::int64_t>(std::llround(epoch_s * 1e6));
}

double from_micros(std::int64_t micros) { return static_cast<double>(micros) / 1e6; }

double round_to_micros(double epoch_s) { return from_micros(to_micros(epoch_s)); }

namespace {

template <typename Enum, std::size_t N>
Enum parse_enum(const std::string& name, const Enum (&values)[N], const char* field) {
  for (Enum v : values) {
    if (name == to_string(v)) return v;
  }
  throw std::runtime_error(std::string("prediction.") + field + ": unknown value '" + name + "'");
}

}  // namespace

namespace {

// JSON has no NaN: a term not known (NaN) is written as null and read back as NaN.
void write_term(JsonWriter& w, double value) {
  if (!std::isnan(value) && !std::isfinite(value)) {
    throw std::invalid_argument("prediction: a term is infinite");
  }
  w.value(value);  // null when NaN
}

double term_from_json(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = j.at(key);
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  return v.get<double>();
}

}  // namespace

void write_prediction(JsonWriter& w, const Prediction& p) {
  // Refused here rather than written unreadable (an unknown predictor would not parse
  // back; P(miss) is -1 when not computed, never NaN).
  if (p.predictor > static_cast<std::uint8_t>(PredictorKind::MissProbability)) {
    throw std::invalid_argument("prediction.predictor: unknown value " +
                                std::to_string(p.predictor));
  }
  if (!std::isfinite(p.miss_probability)) {
    throw std::invalid_argument("prediction.miss_probability: must be finite");
  }
  const auto term = [&w](const char* key, double value) {
    w.key(key);
    write_term(w, value);
  };
  w.begin_object()
      .field("mode", to_string(p.mode))
      .field("verdict", to_string(p.verdict))
      .field("history_count", p.history_count)
      .field("min_history", p.min_history);
  term("deadline_s", p.deadline_s);
  term("cet_s", p.cet_s);
  term("pat_s", p.pat_s);
  term("tat_s", p.tat_s);
  term("tafo_s", p.tafo_s);
  term("tafo_formula_s", p.tafo_formula_s);
  term("tmo_s", p.tmo_s);
  term("auxiliary_correction_s", p.auxiliary_correction_s);
  w.field("criterion", to_string(p.criterion))
      .field("auxiliary_class", to_string(p.auxiliary_class))
      .field("auxiliary_count", p.auxiliary_count)
      .field("reduced", p.reduced);
  term("remaining_s", p.remaining_s);
  term("estimated_return_s", p.estimated_return_s);
  term("estimated_return_base_s", p.estimated_return_base_s);
  term("slack_s", p.slack_s);
  w.field("formula_verdict", to_string(p.formula_verdict))
      .field("predictor", to_string(static_cast<PredictorKind>(p.predictor)))
      .field("miss_probability", p.miss_probability)
      .end_object();
}

std::string prediction_to_json(const Prediction& p) {
  JsonWriter w;
  write_prediction(w, p);
  return w.take();
}

Prediction prediction_from_json(const std::string& json) {
  static const Mode modes[] = {Mode::Learning, Mode::Prediction};
  static const Verdict verdicts[] = {Verdict::Unknown, Verdict::Meet, Verdict::Miss};
  static const CriterionKind kinds[] = {CriterionKind::None, CriterionKind::LatestN,
                                        CriterionKind::All, CriterionKind::TimeWindow};
  static const MajorityClass classes[] = {MajorityClass::Empty, MajorityClass::Same,
                                          MajorityClass::More, MajorityClass::Fewer,
                                          MajorityClass::Tie};
  static const PredictorKind predictors[] = {PredictorKind::PaperFormula,
                                             PredictorKind::MissProbability};
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    Prediction p;
    p.mode = parse_enum(j.at("mode").get<std::string>(), modes, "mode");
    p.verdict = parse_enum(j.at("verdict").get<std::string>(), verdicts, "verdict");
    p.history_count = j.at("history_count").get<std::size_t>();
    p.min_history = j.at("min_history").get<std::size_t>();
    p.deadline_s = term_from_json(j, "deadline_s");
    p.cet_s = term_from_json(j, "cet_s");
    p.pat_s = term_from_json(j, "pat_s");
    p.tat_s = term_from_json(j, "tat_s");
    p.tafo_s = term_from_json(j, "tafo_s");
    p.tafo_formula_s = term_from_json(j, "tafo_formula_s");
    p.tmo_s = term_from_json(j, "tmo_s");
    p.auxiliary_correction_s = term_from_json(j, "auxiliary_correction_s");
    p.criterion = parse_enum(j.at("criterion").get<std::string>(), kinds, "criterion");
    p.auxiliary_class =
        parse_enum(j.at("auxiliary_class").get<std::string>(), classes, "auxiliary_class");
    p.auxiliary_count = j.at("auxiliary_count").get<std::size_t>();
    p.reduced = j.at("reduced").get<bool>();
    p.remaining_s = term_from_json(j, "remaining_s");
    p.estimated_return_s = term_from_json(j, "estimated_return_s");
    p.estimated_return_base_s = term_from_json(j, "estimated_return_base_s");
    p.slack_s = term_from_json(j, "slack_s");
    // Rows written before these fields existed: the formula decided, no P(miss).
    p.formula_verdict = j.contains("formula_verdict")
                            ? parse_enum(j.at("formula_verdict").get<std::string>(), verdicts,
                                         "formula_verdict")
                            : p.verdict;
    p.predictor = static_cast<std::uint8_t>(
        j.contains("predictor")
            ? parse_enum(j.at("predictor").get<std::string>(), predictors, "predictor")
            : PredictorKind::PaperFormula);
    p.miss_probability =
        j.contains("miss_probability") ? j.at("miss_probability").get<double>() : -1.0;
    return p;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("stored prediction is malformed: ") + e.what());
  }
}

namespace {

void write_correction(JsonWriter& w, const AuxiliaryCorrection& c) {
  w.begin_object()
      .field("correction_s", c.correction_s)
      .field("winner", to_string(c.winner))
      .field("records", c.records)
      .field("winning", c.winning)
      .end_object();
}

AuxiliaryCorrection correction_from_json(const nlohmann::json& j) {
  static const MajorityClass classes[] = {MajorityClass::Empty, MajorityClass::Same,
                                          MajorityClass::More, MajorityClass::Fewer,
                                          MajorityClass::Tie};
  AuxiliaryCorrection c;
  c.correction_s = j.at("correction_s").get<double>();
  c.winner = parse_enum(j.at("winner").get<std::string>(), classes, "winner");
  c.records = j.at("records").get<std::size_t>();
  c.winning = j.at("winning").get<std::size_t>();
  return c;
}

}  // namespace

void write_snapshot(JsonWriter& w, const HistorySnapshot& s) {
  w.begin_object();
  if (s.statistics) {
    const RouteStatistics& st = *s.statistics;
    w.key("statistics")
        .begin_object()
        .field("count", st.count)
        .field("pat_s", st.pat_s)
        .field("tat_s", st.tat_s)
        .field("pt_stddev_s", st.pt_stddev_s)
        .field("tt_stddev_s", st.tt_stddev_s)
        .field("rt_stddev_s", st.rt_stddev_s)
        .field("pt_rt_covariance_s2", st.pt_rt_covariance_s2)
        .field("pt_min_s", st.pt_min_s)
        .field("pt_max_s", st.pt_max_s)
        .field("tt_min_s", st.tt_min_s)
        .field("tt_max_s", st.tt_max_s)
        .field("mean_velocity_mps", st.mean_velocity_mps)
        .end_object();
  } else {
    w.null_field("statistics");
  }
  w.field("auxiliary_enabled", s.auxiliary_enabled);
  w.key("criterion")
      .begin_object()
      .field("kind", to_string(s.criterion.kind))
      .field("latest_n", s.criterion.latest_n)
      .field("start_minute", s.criterion.window.start_minute)
      .field("end_minute", s.criterion.window.end_minute)
      .field("weekday_mask", s.criterion.window.weekday_mask)
      .field("month_mask", s.criterion.window.month_mask)
      .end_object();
  w.key("correction");
  write_correction(w, s.correction);
  w.key("option_corrections").begin_array();
  for (const AuxiliaryCorrection& c : s.option_corrections) write_correction(w, c);
  w.end_array().end_object();
}

std::string snapshot_to_json(const HistorySnapshot& s) {
  JsonWriter w;
  write_snapshot(w, s);
  return w.take();
}

HistorySnapshot snapshot_from_json(const std::string& json) {
  static const CriterionKind kinds[] = {CriterionKind::None, CriterionKind::LatestN,
                                        CriterionKind::All, CriterionKind::TimeWindow};
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    HistorySnapshot s;
    if (const nlohmann::json& st = j.at("statistics"); !st.is_null()) {
      RouteStatistics r;
      r.count = st.at("count").get<std::size_t>();
      r.pat_s = st.at("pat_s").get<double>();
      r.tat_s = st.at("tat_s").get<double>();
      r.pt_stddev_s = st.at("pt_stddev_s").get<double>();
      r.tt_stddev_s = st.at("tt_stddev_s").get<double>();
      r.rt_stddev_s = st.at("rt_stddev_s").get<double>();
      r.pt_rt_covariance_s2 = st.at("pt_rt_covariance_s2").get<double>();
      r.pt_min_s = st.at("pt_min_s").get<double>();
      r.pt_max_s = st.at("pt_max_s").get<double>();
      r.tt_min_s = st.at("tt_min_s").get<double>();
      r.tt_max_s = st.at("tt_max_s").get<double>();
      r.mean_velocity_mps = st.at("mean_velocity_mps").get<double>();
      s.statistics = r;
    }
    s.auxiliary_enabled = j.at("auxiliary_enabled").get<bool>();
    const nlohmann::json& c = j.at("criterion");
    s.criterion.kind = parse_enum(c.at("kind").get<std::string>(), kinds, "criterion");
    s.criterion.latest_n = c.at("latest_n").get<int>();
    s.criterion.window.start_minute = c.at("start_minute").get<int>();
    s.criterion.window.end_minute = c.at("end_minute").get<int>();
    s.criterion.window.weekday_mask = c.at("weekday_mask").get<std::uint8_t>();
    s.criterion.window.month_mask = c.at("month_mask").get<std::uint16_t>();
    s.correction = correction_from_json(j.at("correction"));
    for (const nlohmann::json& o : j.at("option_corrections")) {
      s.option_corrections.push_back(correction_from_json(o));
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("stored snapshot is malformed: ") + e.what());
  }
}

std::string strings_to_json(const std::vector<std::string>& values) {
  JsonWriter w;
  w.value(values);
  return w.take();
}

}  // namespace punctual::store_detail
