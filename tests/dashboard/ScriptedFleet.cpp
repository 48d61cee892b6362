// punctual_dashboard_fleet: a scripted fleet for the dashboard's browser test. N robots on one
// DDS participant publish their tasks to a running punctual-service, as punctual-agent would:
// first a few tasks of their common route in no wall time (its history), then live tasks paced on the
// wall clock, poses every --period ms, where every robot whose index ends in 3 is slow on the
// way out (so its prediction at the goal is MISS). The same process reads the service's
// predictions and prints one line per prediction with the wall-clock time it arrived:
//   prediction <robot> <task> <mode> <verdict> <unix ms>
// and "ready" once the live tasks start, "done" at the end.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include <punctual/core/Matching.hpp>
#include <punctual/dds/DdsAgentEvents.hpp>
#include <punctual/dds/DdsDispatcher.hpp>
#include <punctual/dds/DdsParticipant.hpp>
#include <punctual/dds/DdsServiceOutput.hpp>

namespace {

std::atomic<bool> g_stop{false};
void on_signal(int /*sig*/) { g_stop = true; }

std::int64_t wall_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct Robot {
  std::string id;
  punctual::Point home;
  punctual::Point goal;
  bool slow = false;  // slow on the way out of its live tasks: predicted MISS
};

constexpr double kOutS = 20.0;    // robot seconds, home to goal
constexpr double kBackS = 20.0;   // goal to home
constexpr double kDwellS = 12.0;  // at the goal
constexpr double kSlowOutS = 34.0;
// Usual TT 52 s: met; a slow way out (CET 34: DL - CET = 26 < TAT - PAT = 32) is a MISS.
constexpr double kDeadlineS = 60.0;

punctual::TaskStarted started(const Robot& r, const std::string& task, const std::string& env,
                              double t) {
  punctual::TaskStarted s;
  s.task_id = task;
  s.robot_id = r.id;
  s.route.environment = env;
  // Every robot drives "the same" route by name (names decide the match), each from its own
  // place: the fleet learns it together.
  s.route.home = punctual::Station{"dock", r.home, true};
  s.route.goal = punctual::Station{"bay", r.goal, true};
  s.route.obstacle_signature = punctual::obstacle_signature({});
  s.deadline_s = kDeadlineS;
  s.started_at_s = t;
  return s;
}

punctual::TaskProgress progress(const Robot& r, const std::string& task, double elapsed,
                                double out_s, double dwell_s) {
  punctual::TaskProgress p;
  p.task_id = task;
  p.robot_id = r.id;
  p.elapsed_s = elapsed;
  const double dx = r.goal.x_m - r.home.x_m, dy = r.goal.y_m - r.home.y_m;
  const double length = std::hypot(dx, dy);
  double f = 0.0;
  if (elapsed < out_s) {
    p.leg = punctual::Leg::Outbound;
    f = elapsed / out_s;
    p.heading_rad = std::atan2(dy, dx);
    p.velocity_mps = length / out_s;
    p.leg_progress = f;
  } else if (elapsed < out_s + dwell_s) {
    p.leg = punctual::Leg::AtGoal;
    f = 1.0;
    p.heading_rad = std::atan2(dy, dx);
  } else {
    p.leg = punctual::Leg::Return;
    const double b = std::min(1.0, (elapsed - out_s - dwell_s) / kBackS);
    f = 1.0 - b;
    p.heading_rad = std::atan2(-dy, -dx);
    p.velocity_mps = length / kBackS;
    p.leg_progress = b;
  }
  p.pose = punctual::Point{r.home.x_m + f * dx, r.home.y_m + f * dy};
  return p;
}

punctual::GoalReached goal(const Robot& r, const std::string& task, double cet) {
  punctual::GoalReached g;
  g.task_id = task;
  g.robot_id = r.id;
  g.cet_s = cet;
  g.mean_velocity_outbound_mps =
      std::hypot(r.goal.x_m - r.home.x_m, r.goal.y_m - r.home.y_m) / cet;
  return g;
}

punctual::TaskFinished finished(const Robot& r, const std::string& task, double pt, double tt) {
  punctual::TaskFinished f;
  f.task_id = task;
  f.robot_id = r.id;
  f.partial_time_s = pt;
  f.total_time_s = tt;
  f.mean_velocity_mps = 2.0 * std::hypot(r.goal.x_m - r.home.x_m, r.goal.y_m - r.home.y_m) / tt;
  f.end = punctual::EndReason::Completed;
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"punctual_dashboard_fleet: a scripted fleet publishing to punctual-service"};
  punctual::DdsConfig dds;
  dds.name = "punctual-dashboard-fleet";
  dds.participant_profile = punctual::dds::kProfileParticipantLocal;
  int robots = 20;
  int history = 3;
  int live = 2;
  double speed = 4.0;
  int period_ms = 200;
  std::string environment = "warehouse-a";
  std::string run = "fleet";
  app.add_option("--domain", dds.domain_id, "DDS domain id");
  app.add_option("--partition", dds.partition, "DDS partition");
  app.add_option("--qos-profiles", dds.profiles_file, "QoS profiles file");
  app.add_option("--robots", robots, "robots")->check(CLI::Range(1, 5000));
  app.add_option("--history", history, "tasks of the fleet's route published at once first (its history)");
  app.add_option("--live", live, "live tasks per robot, paced on the wall clock");
  app.add_option("--speed", speed, "robot seconds per wall second in the live tasks")->check(CLI::Range(0.1, 1000.0));
  app.add_option("--period", period_ms, "poses every this many wall milliseconds")->check(CLI::Range(10, 10000));
  app.add_option("--environment", environment, "environment id");
  app.add_option("--run", run, "prefix of the task ids");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  try {
    std::vector<Robot> fleet;
    for (int i = 0; i < robots; ++i) {
      Robot r;
      char id[32];
      std::snprintf(id, sizeof id, "robot-%03d", i + 1);
      r.id = id;
      // Columns of 20 along x, rows along y: a 60 m x (5 m a row) floor.
      r.home = punctual::Point{2.0 + 3.0 * (i % 20), 1.0 + 5.0 * (i / 20)};
      r.goal = punctual::Point{r.home.x_m + 1.5, r.home.y_m + 3.5};
      r.slow = (i + 1) % 10 == 3;
      fleet.push_back(r);
    }
    punctual::DdsParticipant participant(dds);
    punctual::DdsDispatcher dispatcher;
    std::mutex out;
    punctual::ServiceOutputCallbacks callbacks;
    callbacks.on_prediction = [&](const punctual::PredictionMessage& m) {
      std::lock_guard<std::mutex> lock(out);
      std::cout << "prediction " << m.robot_id << ' ' << m.task_id << ' '
                << punctual::to_string(m.prediction.mode) << ' '
                << punctual::to_string(m.prediction.verdict) << ' ' << wall_ms() << std::endl;
    };
    punctual::DdsServiceOutputReader reader(participant, callbacks, dispatcher);
    punctual::DdsAgentEventWriter writer(participant);
    if (!writer.wait_for_readers(1, std::chrono::seconds(30))) {
      std::cerr << "punctual_dashboard_fleet: no punctual-service found in 30 s\n";
      return 1;
    }
    // The history: tasks in no wall time, on robot clocks well in the past.
    const double epoch = static_cast<double>(wall_ms()) / 1000.0;
    double t = epoch - 100000.0;
    for (int k = 0; k < history && !g_stop; ++k) {
      const Robot& r = fleet[static_cast<std::size_t>(k) % fleet.size()];
      const std::string task = run + "-h" + std::to_string(k) + "-" + r.id;
      const double jitter = 0.3 * std::sin(static_cast<double>(k * 7));
      writer.on_task_started(started(r, task, environment, t));
      writer.on_goal_reached(goal(r, task, kOutS + jitter));
      writer.on_task_finished(finished(r, task, kOutS + jitter, kOutS + kDwellS + kBackS + 2.0 * jitter));
      t += 100.0;
    }
    (void)writer.unacknowledged(std::chrono::seconds(10));
    {
      std::lock_guard<std::mutex> lock(out);
      std::cout << "ready" << std::endl;
    }
    // Live tasks: robot time = the wall clock times `speed`, from now.
    const double dwell_s = kDwellS;
    for (int k = 0; k < live && !g_stop; ++k) {
      const double start_robot = epoch + 1000.0 * (k + 1);
      const auto wall0 = std::chrono::steady_clock::now();
      struct State { bool goal = false; bool done = false; double out_s = 0.0; std::string task; };
      std::vector<State> states(fleet.size());
      for (std::size_t i = 0; i < fleet.size(); ++i) {
        states[i].task = run + "-l" + std::to_string(k) + "-" + fleet[i].id;
        states[i].out_s = fleet[i].slow ? kSlowOutS : kOutS + 0.05 * static_cast<double>(i % 7);
        writer.on_task_started(started(fleet[i], states[i].task, environment, start_robot));
      }
      bool all_done = false;
      while (!all_done && !g_stop) {
        const double elapsed =
            speed * std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        all_done = true;
        for (std::size_t i = 0; i < fleet.size(); ++i) {
          State& s = states[i];
          if (s.done) continue;
          all_done = false;
          const Robot& r = fleet[i];
          if (!s.goal && elapsed >= s.out_s) {
            writer.on_progress(progress(r, s.task, s.out_s, s.out_s, dwell_s));
            writer.on_goal_reached(goal(r, s.task, s.out_s));
            s.goal = true;
          } else if (elapsed >= s.out_s + dwell_s + kBackS) {
            const double tt = s.out_s + dwell_s + kBackS;
            writer.on_progress(progress(r, s.task, tt, s.out_s, dwell_s));
            writer.on_task_finished(finished(r, s.task, s.out_s, tt));
            s.done = true;
          } else {
            writer.on_progress(progress(r, s.task, elapsed, s.out_s, dwell_s));
          }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(period_ms));
      }
    }
    (void)writer.unacknowledged(std::chrono::seconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    dispatcher.stop();
    std::lock_guard<std::mutex> lock(out);
    std::cout << "done" << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "punctual_dashboard_fleet: " << e.what() << '\n';
    return 1;
  }
}
