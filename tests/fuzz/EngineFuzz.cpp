// Fuzz target: the prediction engine's event handling over the in-memory store. The bytes
// are a configuration (a few choices), a seeded history, then a sequence of events and
// commands (starts, progress, goals, finishes, lost agents, auxiliary commands, estimate
// requests, undecodable samples, an engine restart over the same store), with ids, stations
// and numbers drawn from small pools so that events meet the same tasks, and now and then
// raw values (NaN, infinities, huge numbers, long strings). The engine must reject bad input
// and go on: an exception out of an event handler, a crash or a sanitizer report is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/logger.h>
#include <spdlog/sinks/null_sink.h>

#include <punctual/core/Messages.hpp>
#include <punctual/engine/PredictionEngine.hpp>
#include <punctual/store/MemoryHistoryStore.hpp>

namespace {

using namespace punctual;

// Reads the fuzz bytes front to back; zeros once they run out.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
  bool empty() const { return n_ == 0; }
  std::uint8_t u8() {
    if (n_ == 0) return 0;
    --n_;
    return *p_++;
  }
  double raw_double() {
    double v = 0.0;
    std::uint8_t b[8] = {};
    for (auto& x : b) x = u8();
    std::memcpy(&v, b, sizeof v);
    return v;
  }
  // Mostly plausible values; now and then an edge or a raw one.
  double number() {
    static const double kTable[] = {0.0,   0.5,   1.0,    2.0,   3.0,   5.0,    10.0,  20.0,
                                    30.0,  45.0,  60.0,   95.0,  120.0, 200.0,  -1.0,  1e-300,
                                    1e9,   1e308, -1e308, std::numeric_limits<double>::quiet_NaN(),
                                    std::numeric_limits<double>::infinity(),
                                    -std::numeric_limits<double>::infinity(), 0.25, 7.5};
    const std::uint8_t b = u8();
    if (b >= 250) return raw_double();
    return kTable[b % (sizeof kTable / sizeof kTable[0])];
  }
  int count() {
    static const int kTable[] = {0, 0, 0, 1, 1, 2, 3, -1, std::numeric_limits<int>::max(),
                                 std::numeric_limits<int>::min()};
    return kTable[u8() % (sizeof kTable / sizeof kTable[0])];
  }
  std::string text(std::size_t max) {
    const std::size_t len = u8() % (max + 1);
    std::string s;
    for (std::size_t i = 0; i < len; ++i) s.push_back(static_cast<char>(u8()));
    return s;
  }
  std::string pick(const std::vector<std::string>& pool) {
    const std::uint8_t b = u8();
    if (b == 255) return text(80);
    return pool[b % pool.size()];
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
};

const std::vector<std::string> kTasks = {"t0", "t1", "t2", "t3", "t4", "t5"};
const std::vector<std::string> kRobots = {"r0", "r1", "r2"};
const std::vector<std::string> kEnvs = {"a", "a", "b", ""};

Station station(Bytes& in) {
  switch (in.u8() % 6) {
    case 0: return Station{"dock", Point{0.0, 0.0}};
    case 1: return Station{"shelf", Point{10.0, 4.0}};
    case 2: return Station{"", Point{10.1, 4.0}};
    case 3: return station_by_name("dock");
    case 4: return Station{"far", Point{in.number(), in.number()}};
    default: return Station{in.text(70), Point{in.number(), in.number()}};
  }
}

RouteKey route(Bytes& in) {
  RouteKey r;
  r.environment = in.pick(kEnvs);
  r.home = station(in);
  r.goal = station(in);
  if (in.u8() % 8 == 0) r.obstacle_signature = in.text(40);
  return r;
}

double epoch(Bytes& in) { return 1.7e9 + in.number(); }

EngineConfig config(Bytes& in) {
  EngineConfig c;
  const std::uint8_t a = in.u8();
  const std::uint8_t b = in.u8();
  c.predictor = (a & 1) ? PredictorKind::MissProbability : PredictorKind::PaperFormula;
  c.prediction.min_history = (a & 1) ? 2 + (a >> 1) % 3 : 1 + (a >> 1) % 3;
  c.prediction.tmo_policy = (a & 8) ? TmoPolicy::Observed : TmoPolicy::Fixed;
  c.history_read = (a & 16) ? HistoryRead::Goal : HistoryRead::TaskStart;
  c.early_warning.enabled = (a & 32) != 0;
  c.early_warning.min_interval_s = (a & 64) ? 0.0 : 1.0;
  c.replaced_grace_s = (b & 1) ? 0.0 : 5.0;
  // The service's clock: a second per reading, so that runs are reproducible.
  c.clock_s = [t = 0.0]() mutable { return t += 1.0; };
  c.held_events = (b & 2) ? 2 : 256;
  c.remembered_tasks = (b & 4) ? 2 : 4096;
  AuxiliarySetting aux;
  switch ((b >> 3) % 4) {
    case 0: break;
    case 1:
      aux.enabled = true;
      aux.criterion.kind = CriterionKind::LatestN;
      aux.criterion.latest_n = 2;
      break;
    case 2:
      aux.enabled = true;
      aux.criterion.kind = CriterionKind::TimeWindow;
      aux.criterion.window.start_minute = 22 * 60;
      aux.criterion.window.end_minute = 6 * 60;
      break;
    default:
      aux.mode = AuxiliaryMode::Auto;
      aux.automatic.window = 3;
      aux.automatic.enable_after_wrong = 1;
      break;
  }
  c.auxiliary["a"] = aux;
  return c;
}

void seed_history(Bytes& in, MemoryHistoryStore& store, const MatchingRule& rule) {
  Environment env;
  env.id = "a";
  env.history_capacity = 1 + in.u8() % 8;
  env.history_capacity_scope =
      (in.u8() & 1) ? HistoryCapacityScope::Route : HistoryCapacityScope::Environment;
  store.put_environment(env);
  const int records = in.u8() % 6;
  for (int i = 0; i < records; ++i) {
    HistoryRecord r;
    r.task_id = "h" + std::to_string(i);
    r.route.environment = "a";
    r.route.home = Station{"dock", Point{0.0, 0.0}};
    r.route.goal = Station{"shelf", Point{10.0, 4.0}};
    r.partial_time_s = 40.0 + i;
    r.total_time_s = 85.0 + 2 * i;
    r.mean_velocity_mps = 0.4;
    r.started_at_s = 1.7e9 + 100.0 * i;
    store.add_history(r, rule);
    AuxiliaryRecord x;
    x.task_id = "x" + std::to_string(i);
    x.environment = "a";
    x.home = r.route.home;
    x.goal = r.route.goal;
    x.started_at_s = r.started_at_s;
    x.dif_obstacles = (i % 3) - 1;
    x.dif_time_s = 3.0 * i - 4.0;
    store.add_auxiliary(x, rule);
  }
}

// Publishes into nothing: the target is the engine's handling, not its output.
class NullOutput : public ServiceOutputSink {
 public:
  void publish_prediction(const PredictionMessage&) override {}
  void publish_outcome(const OutcomeMessage&) override {}
  void publish_summary(const EnvironmentSummary&) override {}
  void publish_estimate(const EstimateReply&) override {}
};

std::vector<UnknownObstacle> obstacles(Bytes& in) {
  std::vector<UnknownObstacle> out(in.u8() % 4);
  for (auto& o : out) {
    o.id = in.u8() % 4;
    o.moving = (in.u8() & 1) != 0;
    o.leg = static_cast<Leg>(in.u8() % 4);
    o.position = Point{in.number(), in.number()};
    o.avoidance_time_s = in.number();
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto logger = std::make_shared<spdlog::logger>(
      "fuzz", std::make_shared<spdlog::sinks::null_sink_mt>());
  Bytes in(data, size);
  const EngineConfig cfg = config(in);
  MemoryHistoryStore store;
  seed_history(in, store, cfg.matching);
  NullOutput output;
  auto engine = std::make_unique<PredictionEngine>(store, output, cfg, logger);
  int restarts = 0;
  while (!in.empty()) {
    switch (in.u8() % 12) {
      case 0:
      case 1: {
        TaskStarted e;
        e.task_id = in.pick(kTasks);
        e.robot_id = in.pick(kRobots);
        e.route = route(in);
        const std::size_t known = in.u8() % 3;
        for (std::size_t i = 0; i < known; ++i) {
          e.known_obstacles.push_back(Point{in.number(), 2.0});
        }
        e.deadline_s = in.number();
        e.started_at_s = epoch(in);
        engine->on_task_started(e);
        break;
      }
      case 2:
      case 3: {
        TaskProgress e;
        e.task_id = in.pick(kTasks);
        e.robot_id = in.pick(kRobots);
        e.pose = Point{in.number(), in.number()};
        e.heading_rad = in.number();
        e.velocity_mps = in.number();
        e.leg = static_cast<Leg>(in.u8() % 4);
        e.elapsed_s = in.number();
        e.obstacles = obstacles(in);
        e.leg_progress = (in.u8() & 1) ? -1.0 : in.number();
        engine->on_progress(e);
        break;
      }
      case 4:
      case 5: {
        GoalReached e;
        e.task_id = in.pick(kTasks);
        e.robot_id = in.pick(kRobots);
        e.cet_s = in.number();
        e.fixed_unknown_outbound = in.count();
        e.moving_unknown_outbound = in.count();
        e.fixed_avoidance_outbound_s = in.number();
        e.moving_avoidance_outbound_s = in.number();
        e.mean_velocity_outbound_mps = in.number();
        engine->on_goal_reached(e);
        break;
      }
      case 6:
      case 7: {
        TaskFinished e;
        e.task_id = in.pick(kTasks);
        e.robot_id = in.pick(kRobots);
        e.partial_time_s = in.number();
        e.total_time_s = in.number();
        e.fixed_unknown_outbound = in.count();
        e.fixed_unknown_return = in.count();
        e.moving_unknown_outbound = in.count();
        e.moving_unknown_return = in.count();
        e.mean_velocity_mps = in.number();
        e.end = static_cast<EndReason>(in.u8() % 4);
        engine->on_task_finished(e);
        break;
      }
      case 8: engine->on_agent_lost(in.pick(kRobots)); break;
      case 9: {
        AuxiliaryCommand c;
        c.environment = in.pick(kEnvs);
        c.enabled = (in.u8() & 1) != 0;
        c.criterion.kind = static_cast<CriterionKind>(in.u8() % 4);
        c.criterion.latest_n = in.count();
        c.criterion.window.start_minute = (in.u8() & 1) ? in.count() : in.u8() * 6;
        c.criterion.window.end_minute = (in.u8() & 1) ? in.count() : in.u8() * 6;
        c.criterion.window.weekday_mask = in.u8();
        c.criterion.window.month_mask = static_cast<std::uint16_t>(in.u8() << 4 | in.u8());
        engine->on_auxiliary_command(c);
        break;
      }
      case 10: {
        EstimateRequest r;
        r.request_id = in.text(70);
        r.route = route(in);
        engine->on_estimate_request(r);
        break;
      }
      default: {
        const std::uint8_t what = in.u8();
        if (what % 4 == 0 && restarts < 3) {
          // A restart over the same store: the tasks in flight are resumed.
          ++restarts;
          engine.reset();
          engine = std::make_unique<PredictionEngine>(store, output, cfg, logger);
        } else if (what % 4 == 1) {
          engine->publish_summaries();
        } else if (what % 8 == 2) {
          engine->expire_replaced();
        } else {
          engine->on_undecodable(in.text(20));
        }
        break;
      }
    }
  }
  (void)engine->stats();
  return 0;
}
