// The journal's text: every entry reads back as written, whatever its strings and numbers,
// and a string that is not UTF-8 is refused rather than written unreadable.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "Journal.hpp"
#include "JsonWriter.hpp"
#include "StoreText.hpp"

namespace punctual::store_detail {
namespace {

using Json = nlohmann::json;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// The same double, bit for bit (NaN: any NaN).
void expect_same(double a, double b, const char* what) {
  if (std::isnan(a)) {
    EXPECT_TRUE(std::isnan(b)) << what;
  } else {
    EXPECT_EQ(bits(a), bits(b)) << what << ": " << a << " against " << b;
  }
}

TEST(JsonWriter, StringsAreEscapedSoThatAJsonReaderGetsThemBackByteForByte) {
  std::string all_ascii;
  for (int c = 1; c < 128; ++c) all_ascii += static_cast<char>(c);
  const std::vector<std::string> texts = {
      "", "plain", "quote\" backslash\\ slash/", "line\nfeed\rtab\tbell\a\b\f",
      std::string("nul\0inside", 10), all_ascii,
      "\xC3\xA9t\xC3\xA9 \xE2\x82\xAC \xF0\x9F\xA4\x96",  // été € and a robot face
      "\xED\x9F\xBF\xEE\x80\x80\xF4\x8F\xBF\xBF"};       // U+D7FF, U+E000, U+10FFFF
  for (const std::string& t : texts) {
    JsonWriter w;
    w.begin_object().field("s", t).end_object();
    const Json j = Json::parse(w.text());
    EXPECT_EQ(j.at("s").get<std::string>(), t) << w.text();
  }
}

TEST(JsonWriter, AStringThatIsNotUtf8IsRefused) {
  for (const char* bad : {"\x80", "a\xC0\x80", "\xC1\xBF", "\xE0\x80\xAF", "\xED\xA0\x80",
                          "\xF0\x80\x80\x80", "\xF4\x90\x80\x80", "\xF5\x80\x80\x80", "\xFF",
                          "\xC3", "\xE2\x82", "\xF0\x9F\xA4"}) {
    JsonWriter w;
    EXPECT_THROW(w.value(std::string(bad)), std::invalid_argument) << bad;
    // nlohmann::json refuses the same strings (so they never were written before).
    EXPECT_THROW((void)Json(std::string(bad)).dump(), Json::type_error) << bad;
  }
}

TEST(JsonWriter, NumbersReadBackBitForBitAndNonFiniteOnesAsNull) {
  std::mt19937_64 random(7);
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                0.1,
                                1.7e9 + 0.123456,
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::lowest(),
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min(),
                                1e21,
                                123456789012345680000.0};
  for (int i = 0; i < 2000; ++i) {
    double v = 0.0;
    const std::uint64_t b = random();
    std::memcpy(&v, &b, sizeof v);
    if (std::isfinite(v)) values.push_back(v);
  }
  JsonWriter w;
  w.begin_array();
  for (double v : values) w.value(v);
  w.value(kNaN).value(std::numeric_limits<double>::infinity());
  w.value(std::numeric_limits<std::int64_t>::min()).value(std::numeric_limits<std::uint64_t>::max());
  w.value(true).value(false).null();
  w.end_array();
  const Json j = Json::parse(w.text());
  ASSERT_EQ(j.size(), values.size() + 7);
  for (std::size_t i = 0; i < values.size(); ++i) expect_same(values[i], j[i].get<double>(), "number");
  EXPECT_TRUE(j[values.size()].is_null());
  EXPECT_TRUE(j[values.size() + 1].is_null());
  EXPECT_EQ(j[values.size() + 2].get<std::int64_t>(), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(j[values.size() + 3].get<std::uint64_t>(), std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(j[values.size() + 4], true);
  EXPECT_EQ(j[values.size() + 5], false);
  EXPECT_TRUE(j[values.size() + 6].is_null());
}

TEST(JsonWriter, NestedObjectsAndArraysAreSeparatedRightly) {
  JsonWriter w;
  w.begin_object().field("a", 1).key("b").begin_array();
  w.begin_object().end_object().begin_array().end_array().begin_object().field("c", "d");
  w.key("e").begin_array().value(1).value(2).end_array().end_object();
  w.end_array().field("f", std::vector<std::string>{"x", "y"}).end_object();
  EXPECT_EQ(w.text(), R"({"a":1,"b":[{},[],{"c":"d","e":[1,2]}],"f":["x","y"]})");
  EXPECT_TRUE(Json::accept(w.text()));
}

// ---- journal entries ----

const char* const kNames[] = {"robot-1", "wh \"a\"", "back\\slash", "tab\there",
                              "\xC3\xA9tag\xC3\xA8re", "line\nbreak", "ctl\x01\x1f"};

std::string name(std::mt19937_64& r) { return kNames[r() % std::size(kNames)]; }

double number(std::mt19937_64& r) {
  switch (r() % 6) {
    case 0: return kNaN;
    case 1: return -0.0;
    case 2: return 1.7e9 + static_cast<double>(r() % 1000000) / 1e6;
    default: return std::ldexp(static_cast<double>(r() % 1000000007), -static_cast<int>(r() % 40));
  }
}

Station station(std::mt19937_64& r) { return Station{name(r), Point{number(r), number(r)}}; }

RouteKey route(std::mt19937_64& r) {
  RouteKey k;
  k.environment = name(r);
  k.home = station(r);
  k.goal = station(r);
  k.obstacle_signature = name(r);
  return k;
}

std::vector<Point> points(std::mt19937_64& r) {
  std::vector<Point> p(r() % 4);
  for (Point& q : p) q = Point{number(r), number(r)};
  return p;
}

HistoryRecord history(std::mt19937_64& r) {
  HistoryRecord h;
  h.task_id = name(r);
  h.route = route(r);
  h.partial_time_s = number(r);
  h.total_time_s = number(r);
  h.known_obstacle_count = static_cast<int>(r() % 9);
  h.mean_velocity_mps = number(r);
  h.known_obstacles = points(r);
  h.started_at_s = number(r);
  return h;
}

AuxiliaryRecord auxiliary(std::mt19937_64& r) {
  AuxiliaryRecord a;
  a.task_id = name(r);
  a.environment = name(r);
  a.home = station(r);
  a.goal = station(r);
  a.started_at_s = number(r);
  a.dif_obstacles = static_cast<int>(r() % 7) - 3;
  a.dif_time_s = number(r);
  return a;
}

// A finite number (what the store's checks let through where null would not read back).
double finite(std::mt19937_64& r) {
  const double v = number(r);
  return std::isnan(v) ? 2.5 : v;
}

// The entries that carry the matching rule's tolerance.
bool carries_rule(JournalOp op) {
  return op == JournalOp::SetRouteCapacity || op == JournalOp::AddHistory ||
         op == JournalOp::AddAuxiliary || op == JournalOp::FinishTask;
}

JournalEntry entry(std::mt19937_64& r, JournalOp op) {
  JournalEntry e;
  e.seq = r();
  e.op = op;
  if (carries_rule(op)) e.rule.tolerance_m = finite(r);
  switch (op) {
    case JournalOp::PutEnvironment:
      e.environment.id = name(r);
      e.environment.time_zone = "Europe/Madrid";
      e.environment.history_capacity = static_cast<std::int64_t>(r() % 5000);
      break;
    case JournalOp::SetRouteCapacity:
      e.route = route(r);
      if (r() % 2) e.capacity = static_cast<std::int64_t>(r() % 100);
      break;
    case JournalOp::AddHistory: e.history = history(r); break;
    case JournalOp::AddAuxiliary: e.auxiliary = auxiliary(r); break;
    case JournalOp::StartTask:
      e.started.task_id = name(r);
      e.started.robot_id = name(r);
      e.started.route = route(r);
      e.started.known_obstacles = points(r);
      e.started.deadline_s = number(r);
      e.started.started_at_s = number(r);
      if (r() % 3) {
        HistorySnapshot s;
        if (r() % 2) {
          RouteStatistics st;
          st.count = r() % 1000;
          st.pat_s = finite(r);
          st.tat_s = finite(r);
          st.pt_stddev_s = finite(r);
          st.mean_velocity_mps = finite(r);
          s.statistics = st;
        }
        s.auxiliary_enabled = r() % 2 == 0;
        s.criterion.kind = CriterionKind::TimeWindow;
        s.criterion.latest_n = static_cast<int>(r() % 50);
        s.criterion.window.weekday_mask = static_cast<std::uint8_t>(r() % 128);
        s.correction.correction_s = finite(r);
        s.correction.records = r() % 20;
        s.option_corrections.resize(r() % 3);
        e.snapshot = s;
      }
      break;
    case JournalOp::RecordGoal:
      e.goal.task_id = name(r);
      e.goal.robot_id = name(r);
      e.goal.cet_s = number(r);
      e.goal.fixed_unknown_outbound = static_cast<int>(r() % 5);
      e.goal.fixed_avoidance_outbound_s = number(r);
      e.goal.mean_velocity_outbound_mps = number(r);
      e.prediction.mode = Mode::Prediction;
      e.prediction.verdict = Verdict::Miss;
      e.prediction.history_count = r() % 1000;
      e.prediction.cet_s = number(r);
      e.prediction.slack_s = number(r);
      e.prediction.miss_probability = finite(r);
      break;
    case JournalOp::FinishTask:
      e.result.task_id = name(r);
      e.result.route = route(r);
      e.result.started_at_s = number(r);
      e.result.total_time_s = number(r);
      e.result.moving_unknown_return = static_cast<int>(r() % 5);
      e.result.known_obstacles = points(r);
      e.result.end = EndReason::Completed;
      e.booking.deadline_met = r() % 2 == 0;
      if (r() % 2) e.booking.main_record = history(r);
      if (r() % 2) e.booking.auxiliary_record = auxiliary(r);
      if (r() % 2) e.booking.prediction_correct = r() % 2 == 0;
      break;
    case JournalOp::AbandonTask: e.task_id = name(r); break;
    case JournalOp::AuxiliaryRetention:
      if (r() % 2) e.retention.cutoff_s = finite(r);
      if (r() % 2) e.retention.max_per_trip = static_cast<std::int64_t>(r() % 300);
      e.retention.environments = {name(r), name(r)};
      break;
  }
  return e;
}

void expect_same_route(const RouteKey& a, const RouteKey& b) {
  EXPECT_EQ(a.environment, b.environment);
  EXPECT_EQ(a.home.name, b.home.name);
  EXPECT_EQ(a.goal.name, b.goal.name);
  expect_same(a.home.position.x_m, b.home.position.x_m, "home.x");
  expect_same(a.goal.position.y_m, b.goal.position.y_m, "goal.y");
  EXPECT_EQ(a.obstacle_signature, b.obstacle_signature);
}

TEST(Journal, EveryKindOfEntryReadsBackAsWritten) {
  std::mt19937_64 r(11);
  const JournalOp ops[] = {JournalOp::PutEnvironment, JournalOp::SetRouteCapacity,
                           JournalOp::AddHistory,     JournalOp::AddAuxiliary,
                           JournalOp::StartTask,      JournalOp::RecordGoal,
                           JournalOp::FinishTask,     JournalOp::AbandonTask,
                           JournalOp::AuxiliaryRetention};
  for (int round = 0; round < 200; ++round) {
    for (JournalOp op : ops) {
      const JournalEntry e = entry(r, op);
      const std::string line = encode(e);
      ASSERT_EQ(line.find('\n'), std::string::npos) << "one line: " << line;
      const JournalEntry d = decode(line);
      // Written again, the entry read back is the same line: nothing was lost or changed.
      ASSERT_EQ(encode(d), line);
      EXPECT_EQ(d.seq, e.seq);
      EXPECT_EQ(d.op, e.op);
      if (carries_rule(op)) expect_same(d.rule.tolerance_m, e.rule.tolerance_m, "tolerance");
      switch (op) {
        case JournalOp::PutEnvironment:
          EXPECT_EQ(d.environment.id, e.environment.id);
          EXPECT_EQ(d.environment.history_capacity, e.environment.history_capacity);
          break;
        case JournalOp::SetRouteCapacity:
          expect_same_route(d.route, e.route);
          EXPECT_EQ(d.capacity, e.capacity);
          break;
        case JournalOp::AddHistory:
          EXPECT_EQ(d.history.task_id, e.history.task_id);
          expect_same_route(d.history.route, e.history.route);
          expect_same(d.history.total_time_s, e.history.total_time_s, "tt");
          ASSERT_EQ(d.history.known_obstacles.size(), e.history.known_obstacles.size());
          break;
        case JournalOp::AddAuxiliary:
          EXPECT_EQ(d.auxiliary.environment, e.auxiliary.environment);
          EXPECT_EQ(d.auxiliary.dif_obstacles, e.auxiliary.dif_obstacles);
          expect_same(d.auxiliary.dif_time_s, e.auxiliary.dif_time_s, "dif_time");
          break;
        case JournalOp::StartTask:
          EXPECT_EQ(d.started.task_id, e.started.task_id);
          EXPECT_EQ(d.started.robot_id, e.started.robot_id);
          expect_same(d.started.deadline_s, e.started.deadline_s, "deadline");
          ASSERT_EQ(d.snapshot.has_value(), e.snapshot.has_value());
          if (e.snapshot) {
            ASSERT_EQ(d.snapshot->statistics.has_value(), e.snapshot->statistics.has_value());
            if (e.snapshot->statistics) {
              EXPECT_EQ(d.snapshot->statistics->count, e.snapshot->statistics->count);
              expect_same(d.snapshot->statistics->pat_s, e.snapshot->statistics->pat_s, "pat");
            }
            EXPECT_EQ(d.snapshot->option_corrections.size(), e.snapshot->option_corrections.size());
            EXPECT_EQ(d.snapshot->criterion.window.weekday_mask,
                      e.snapshot->criterion.window.weekday_mask);
          }
          break;
        case JournalOp::RecordGoal:
          EXPECT_EQ(d.goal.task_id, e.goal.task_id);
          expect_same(d.goal.cet_s, e.goal.cet_s, "cet");
          EXPECT_EQ(d.prediction.verdict, e.prediction.verdict);
          EXPECT_EQ(d.prediction.history_count, e.prediction.history_count);
          expect_same(d.prediction.slack_s, e.prediction.slack_s, "slack");
          expect_same(d.prediction.miss_probability, e.prediction.miss_probability, "p_miss");
          break;
        case JournalOp::FinishTask:
          EXPECT_EQ(d.result.task_id, e.result.task_id);
          expect_same(d.result.total_time_s, e.result.total_time_s, "tt");
          EXPECT_EQ(d.booking.deadline_met, e.booking.deadline_met);
          EXPECT_EQ(d.booking.main_record.has_value(), e.booking.main_record.has_value());
          EXPECT_EQ(d.booking.auxiliary_record.has_value(), e.booking.auxiliary_record.has_value());
          EXPECT_EQ(d.booking.prediction_correct, e.booking.prediction_correct);
          break;
        case JournalOp::AbandonTask: EXPECT_EQ(d.task_id, e.task_id); break;
        case JournalOp::AuxiliaryRetention:
          EXPECT_EQ(d.retention.max_per_trip, e.retention.max_per_trip);
          EXPECT_EQ(d.retention.environments, e.retention.environments);
          break;
      }
    }
  }
}

// A journal written before this writer (nlohmann::json's dump: keys sorted) still reads.
TEST(Journal, ALineWithItsKeysInAnotherOrderReadsTheSame) {
  std::mt19937_64 r(5);
  for (JournalOp op : {JournalOp::StartTask, JournalOp::RecordGoal, JournalOp::FinishTask}) {
    const JournalEntry e = entry(r, op);
    const std::string line = encode(e);
    const std::string sorted = Json::parse(line).dump();  // std::map: sorted keys
    ASSERT_NE(sorted, line);
    EXPECT_EQ(encode(decode(sorted)), line);
  }
}

TEST(Journal, AnEntryWithAStringThatIsNotUtf8IsRefusedNotWrittenUnreadable) {
  std::mt19937_64 r(3);
  JournalEntry e = entry(r, JournalOp::RecordGoal);
  e.goal.task_id = "bad\xC0\x80id";
  EXPECT_THROW((void)encode(e), std::invalid_argument);
}

TEST(StoreText, APredictionAndASnapshotReadBackFromTheirJson) {
  std::mt19937_64 r(9);
  const JournalEntry g = entry(r, JournalOp::RecordGoal);
  const Prediction p = prediction_from_json(prediction_to_json(g.prediction));
  EXPECT_EQ(prediction_to_json(p), prediction_to_json(g.prediction));
  Prediction infinite = g.prediction;
  infinite.tat_s = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)prediction_to_json(infinite), std::invalid_argument);
  JournalEntry s = entry(r, JournalOp::StartTask);
  while (!s.snapshot) s = entry(r, JournalOp::StartTask);
  EXPECT_EQ(snapshot_to_json(snapshot_from_json(snapshot_to_json(*s.snapshot))),
            snapshot_to_json(*s.snapshot));
  EXPECT_EQ(strings_to_json({"a", "b\"c"}), R"(["a","b\"c"])");
}

}  // namespace
}  // namespace punctual::store_detail
