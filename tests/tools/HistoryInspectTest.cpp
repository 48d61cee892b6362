// punctual-history inspect and export over a store filled by the demo: three routes from
// "home" (0, 0) to goal-c1..goal-c3 at (10, 0), each with its own known obstacles.

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include <punctual/store/MemoryHistoryStore.hpp>

#include "HistoryInspect.hpp"
#include "HistoryTool.hpp"

namespace punctual {
namespace {

MemoryHistoryStore& demo_store() {
  static MemoryHistoryStore store;
  static bool filled = false;
  if (!filled) {
    HistoryDemoOptions o;
    o.records_per_route = 30;
    std::ostringstream ignored;
    run_history_demo(store, o, ignored);
    filled = true;
  }
  return store;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(HistoryInspect, ListsTheEnvironmentAndEveryRouteWithItsStatistics) {
  RouteQuery q;
  q.environment = "demo-lab";
  std::ostringstream out;
  run_history_inspect(demo_store(), q, 5, out);
  const std::string text = out.str();
  EXPECT_NE(text.find("environment demo-lab (Europe/Lisbon): capacity 90 (per environment), 90 "
                      "main-history records on 3 routes"),
            std::string::npos)
      << text;
  for (const char* goal : {"goal-c1", "goal-c2", "goal-c3"}) {
    EXPECT_NE(text.find(std::string("home (0.00, 0.00) -> ") + goal), std::string::npos) << text;
  }
  EXPECT_EQ(count_of(text, "     30  "), 3u) << text;
  EXPECT_EQ(text.find("route 1: latest"), std::string::npos) << "records shown without a route: " << text;
}

TEST(HistoryInspect, ARouteShowsItsLatestRecordsAndItsAuxiliaryRecords) {
  RouteQuery q;
  q.environment = "demo-lab";
  q.home = parse_station_spec("home", "--home");
  q.goal = parse_station_spec("goal-c2", "--goal");
  std::ostringstream out;
  run_history_inspect(demo_store(), q, 4, out);
  const std::string text = out.str();
  EXPECT_NE(text.find("route 1: latest 4 of 30 records"), std::string::npos) << text;
  EXPECT_NE(text.find("demo-lab-r1-29"), std::string::npos) << "the newest record: " << text;
  EXPECT_EQ(text.find("demo-lab-r1-25"), std::string::npos) << "older than the latest 4: " << text;
  EXPECT_NE(text.find("route 1: auxiliary records of its home and goal: 6"), std::string::npos)
      << text;
  EXPECT_EQ(text.find("goal-c1"), std::string::npos) << "another route: " << text;
}

TEST(HistoryInspect, AnUnknownEnvironmentOrStationIsAnErrorOrSaidSo) {
  RouteQuery q;
  q.environment = "demo-lbb";
  std::ostringstream out;
  EXPECT_THROW(run_history_inspect(demo_store(), q, 5, out), std::invalid_argument);
  q.environment = "demo-lab";
  q.goal = parse_station_spec("goal-zz", "--goal");
  run_history_inspect(demo_store(), q, 5, out);
  EXPECT_NE(out.str().find("no route of this environment matches"), std::string::npos) << out.str();
}

TEST(HistoryInspect, StationsParseAsNamesCoordinatesOrBoth) {
  const Station n = parse_station_spec("dock-1", "--home");
  EXPECT_EQ(n.name, "dock-1");
  EXPECT_FALSE(n.has_position);
  const Station c = parse_station_spec("3.5,-2", "--home");
  EXPECT_TRUE(c.name.empty());
  EXPECT_TRUE(c.has_position);
  EXPECT_DOUBLE_EQ(c.position.y_m, -2.0);
  const Station b = parse_station_spec("shelf@1,2", "--goal");
  EXPECT_EQ(b.name, "shelf");
  EXPECT_DOUBLE_EQ(b.position.x_m, 1.0);
  for (const char* bad : {"", "@1,2", "x@1,y", "x@nan,2"}) {
    EXPECT_THROW(parse_station_spec(bad, "--goal"), std::invalid_argument) << bad;
  }
}

TEST(HistoryExport, WritesEveryRecordOfTheRouteOldestFirstAsCsvOrJsonLines) {
  RouteQuery q;
  q.environment = "demo-lab";
  q.goal = parse_station_spec("10,0", "--goal");  // by coordinates: all three routes
  std::ostringstream csv;
  EXPECT_EQ(run_history_export(demo_store(), q, false, ExportFormat::Csv, csv), 90u);
  const std::string text = csv.str();
  EXPECT_EQ(text.rfind("task_id,started_at,home,home_x_m,home_y_m,goal,goal_x_m,goal_y_m,obstacle_signature,", 0), 0u);
  EXPECT_EQ(count_of(text, "\n"), 91u);
  EXPECT_LT(text.find("demo-lab-r0-0,"), text.find("demo-lab-r0-1,"));
  EXPECT_NE(text.find(",home,0.000000,0.000000,goal-c1,10.000000,0.000000,"), std::string::npos)
      << text.substr(0, 400);

  q.goal = parse_station_spec("goal-c3", "--goal");
  std::ostringstream jsonl;
  EXPECT_EQ(run_history_export(demo_store(), q, false, ExportFormat::Jsonl, jsonl), 30u);
  std::istringstream lines(jsonl.str());
  std::string first;
  std::getline(lines, first);
  const nlohmann::json j = nlohmann::json::parse(first);
  EXPECT_EQ(j.at("task_id"), "demo-lab-r2-0");
  EXPECT_EQ(j.at("goal").at("name"), "goal-c3");
  EXPECT_EQ(j.at("known_obstacles").size(), 5u);
  EXPECT_GT(j.at("total_time_s").get<double>(), j.at("partial_time_s").get<double>());

  std::ostringstream aux;
  EXPECT_EQ(run_history_export(demo_store(), q, true, ExportFormat::Csv, aux), 6u);
  EXPECT_EQ(aux.str().rfind("task_id,started_at,home,home_x_m,home_y_m,goal,goal_x_m,goal_y_m,dif_obstacles,"
                            "dif_time_s\n", 0), 0u);
}

TEST(HistoryExport, AFormatOtherThanCsvOrJsonlIsRefused) {
  EXPECT_THROW(parse_export_format("xml"), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
