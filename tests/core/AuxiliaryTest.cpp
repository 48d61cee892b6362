#include <punctual/core/Auxiliary.hpp>
#include <punctual/core/Matching.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <stdexcept>
#include <string>
#include <vector>

namespace punctual {
namespace {

double utc(int year, int month, int day, int hour, int minute) {
  std::tm tm{};
  tm.tm_year = year - 1900;
  tm.tm_mon = month - 1;
  tm.tm_mday = day;
  tm.tm_hour = hour;
  tm.tm_min = minute;
  return static_cast<double>(timegm(&tm));
}

AuxiliaryRecord aux(const std::string& id, double when, Point home, Point goal, int dif_obs,
                    double dif_time) {
  AuxiliaryRecord r;
  r.task_id = id;
  r.environment = "lab";
  r.home.position = home;
  r.goal.position = goal;
  r.started_at_s = when;
  r.dif_obstacles = dif_obs;
  r.dif_time_s = dif_time;
  return r;
}

// Table II of the paper (Mon Mar 10 is 2014-03-10), coordinates as printed.
std::vector<AuxiliaryRecord> table_two() {
  const Point a{425, -8778}, b{6255, 766}, c{-234, 678}, d{-444, 234};
  return {
      aux("t1", utc(2014, 3, 10, 21, 4), a, b, +1, 7.2),
      aux("t2", utc(2014, 3, 10, 19, 23), c, b, -1, -9.3),
      aux("t3", utc(2014, 3, 10, 22, 4), a, b, 0, 0.3),
      aux("t4", utc(2014, 3, 10, 22, 14), a, b, +1, 8.6),
      aux("t5", utc(2014, 3, 11, 9, 2), c, d, 0, -0.4),
      aux("t6", utc(2014, 3, 11, 12, 15), a, b, +1, 8.4),
      aux("t7", utc(2014, 3, 12, 23, 4), a, d, +2, 15.3),
  };
}

std::vector<AuxiliaryRecord> of_route(const std::vector<AuxiliaryRecord>& all, Point home,
                                      Point goal) {
  RouteKey key;
  key.environment = "lab";
  key.home.position = home;
  key.goal.position = goal;
  MatchingRule rule;
  std::vector<AuxiliaryRecord> out;
  for (const auto& r : all) {
    if (auxiliary_matches(key, r, rule)) out.push_back(r);
  }
  return out;
}

TEST(Auxiliary, PaperWorkedExampleLatestFour) {
  const auto route = of_route(table_two(), {425, -8778}, {6255, 766});
  ASSERT_EQ(route.size(), 4U);
  AuxiliaryCriterion c;
  c.kind = CriterionKind::LatestN;
  c.latest_n = 4;
  const auto chosen = select_auxiliary(route, c, "UTC");
  ASSERT_EQ(chosen.size(), 4U);
  EXPECT_EQ(chosen.front().task_id, "t6");  // newest first
  const AuxiliaryCorrection corr = apply_majority_rule(chosen);
  EXPECT_EQ(corr.winner, MajorityClass::More);
  EXPECT_EQ(corr.records, 4U);
  EXPECT_EQ(corr.winning, 3U);
  EXPECT_NEAR(corr.correction_s, (7.2 + 8.6 + 8.4) / 3.0, 1e-12);
  EXPECT_NEAR(corr.correction_s, 8.06, 0.01);  // the paper prints 8.06 s
}

TEST(Auxiliary, LatestOneReliesOnTheLastExecution) {
  auto route = of_route(table_two(), {425, -8778}, {6255, 766});
  AuxiliaryCriterion c;
  c.kind = CriterionKind::LatestN;
  c.latest_n = 1;
  const auto chosen = select_auxiliary(route, c, "UTC");
  ASSERT_EQ(chosen.size(), 1U);
  EXPECT_EQ(chosen[0].task_id, "t6");
  EXPECT_NEAR(apply_majority_rule(chosen).correction_s, 8.4, 1e-12);
}

TEST(Auxiliary, AllCriterionReturnsEveryRecordOfTheRoute) {
  auto route = of_route(table_two(), {-234, 678}, {6255, 766});
  AuxiliaryCriterion c;
  c.kind = CriterionKind::All;
  const auto chosen = select_auxiliary(route, c, "UTC");
  ASSERT_EQ(chosen.size(), 1U);
  const auto corr = apply_majority_rule(chosen);
  EXPECT_EQ(corr.winner, MajorityClass::Fewer);
  EXPECT_NEAR(corr.correction_s, -9.3, 1e-12);
}

TEST(Auxiliary, NoneCriterionSelectsNothing) {
  AuxiliaryCriterion c;
  c.kind = CriterionKind::None;
  EXPECT_TRUE(select_auxiliary(table_two(), c, "UTC").empty());
}

TEST(Auxiliary, MajoritySameMeansNoCorrection) {
  std::vector<AuxiliaryRecord> r = {aux("a", 1, {}, {}, 0, 1.0), aux("b", 2, {}, {}, 0, -0.5),
                                    aux("c", 3, {}, {}, 1, 9.0)};
  const auto corr = apply_majority_rule(r);
  EXPECT_EQ(corr.winner, MajorityClass::Same);
  EXPECT_DOUBLE_EQ(corr.correction_s, 0.0);
}

TEST(Auxiliary, PluralityOfMoreIncludesDifferentCounts) {
  std::vector<AuxiliaryRecord> r = {aux("a", 1, {}, {}, 1, 8.0), aux("b", 2, {}, {}, 2, 16.0),
                                    aux("c", 3, {}, {}, 0, 0.0), aux("d", 4, {}, {}, -1, -7.0)};
  const auto corr = apply_majority_rule(r);
  EXPECT_EQ(corr.winner, MajorityClass::More);
  EXPECT_DOUBLE_EQ(corr.correction_s, 12.0);
}

TEST(Auxiliary, TiesGiveNoCorrection) {
  std::vector<AuxiliaryRecord> r = {aux("a", 1, {}, {}, 1, 8.0), aux("b", 2, {}, {}, 0, 0.0)};
  auto corr = apply_majority_rule(r);
  EXPECT_EQ(corr.winner, MajorityClass::Tie);
  EXPECT_DOUBLE_EQ(corr.correction_s, 0.0);
  r = {aux("a", 1, {}, {}, 1, 8.0), aux("b", 2, {}, {}, -1, -8.0)};
  corr = apply_majority_rule(r);
  EXPECT_EQ(corr.winner, MajorityClass::Tie);
  EXPECT_DOUBLE_EQ(corr.correction_s, 0.0);
}

TEST(Auxiliary, EmptyGivesNoCorrection) {
  const auto corr = apply_majority_rule({});
  EXPECT_EQ(corr.winner, MajorityClass::Empty);
  EXPECT_EQ(corr.records, 0U);
  EXPECT_DOUBLE_EQ(corr.correction_s, 0.0);
}

TEST(Auxiliary, LocalTimeFollowsTheZone) {
  // 2014-03-10 21:04 UTC is 18:04 in Sao Paulo (UTC-3, no DST in March 2014 after Feb 16).
  const double t = utc(2014, 3, 10, 21, 4);
  const LocalTime u = to_local_time(t, "UTC");
  EXPECT_EQ(u.minute_of_day, 21 * 60 + 4);
  EXPECT_EQ(u.iso_weekday, 1);
  EXPECT_EQ(u.month, 3);
  const LocalTime s = to_local_time(t, "America/Sao_Paulo");
  EXPECT_EQ(s.minute_of_day, 18 * 60 + 4);
  // Crossing midnight changes the weekday: 02:00 UTC Tuesday is 23:00 Monday in Sao Paulo.
  const LocalTime m = to_local_time(utc(2014, 3, 11, 2, 0), "America/Sao_Paulo");
  EXPECT_EQ(m.iso_weekday, 1);
  EXPECT_EQ(m.minute_of_day, 23 * 60);
  EXPECT_THROW(to_local_time(t, "Mars/Olympus_Mons"), std::invalid_argument);
  EXPECT_THROW(to_local_time(t, "../../etc/passwd"), std::invalid_argument);
}

// A finite time outside what time_t and the calendar hold was cast to time_t (undefined
// behaviour, reported by UBSan for a task started at 1e300): now refused.
TEST(Auxiliary, LocalTimeRefusesATimeBeyondTheCalendar) {
  EXPECT_THROW(to_local_time(1e300, "UTC"), std::invalid_argument);
  EXPECT_THROW(to_local_time(-1e300, "UTC"), std::invalid_argument);
  EXPECT_THROW(to_local_time(1e17, "UTC"), std::invalid_argument);
  EXPECT_NO_THROW(to_local_time(4102444800.0, "UTC"));  // 2100-01-01
}

TEST(Auxiliary, TimeWindowRangeWeekdayMonth) {
  TimeWindow w;
  w.start_minute = 21 * 60;
  w.end_minute = 23 * 60;
  EXPECT_TRUE(in_window(w, {21 * 60, 1, 3}));
  EXPECT_TRUE(in_window(w, {22 * 60 + 59, 1, 3}));
  EXPECT_FALSE(in_window(w, {23 * 60, 1, 3}));  // end exclusive
  EXPECT_FALSE(in_window(w, {20 * 60 + 59, 1, 3}));
  w.weekday_mask = 1U << 1;  // Tuesday only
  EXPECT_FALSE(in_window(w, {21 * 60 + 30, 1, 3}));
  EXPECT_TRUE(in_window(w, {21 * 60 + 30, 2, 3}));
  w.month_mask = 1U << 3;  // April only
  EXPECT_FALSE(in_window(w, {21 * 60 + 30, 2, 3}));
  EXPECT_TRUE(in_window(w, {21 * 60 + 30, 2, 4}));
}

TEST(Auxiliary, TimeWindowWrapsOverMidnightAndWholeDay) {
  TimeWindow w;
  w.start_minute = 22 * 60;
  w.end_minute = 6 * 60;
  EXPECT_TRUE(in_window(w, {23 * 60, 1, 1}));
  EXPECT_TRUE(in_window(w, {5 * 60, 1, 1}));
  EXPECT_FALSE(in_window(w, {12 * 60, 1, 1}));
  w.end_minute = w.start_minute;
  EXPECT_TRUE(in_window(w, {12 * 60, 1, 1}));
}

TEST(Auxiliary, TimeWindowCriterionOnTableTwo) {
  // Evening peak 21:00-23:00 UTC, Mondays only: t1, t3, t4 of the first route.
  auto route = of_route(table_two(), {425, -8778}, {6255, 766});
  AuxiliaryCriterion c;
  c.kind = CriterionKind::TimeWindow;
  c.window.start_minute = 21 * 60;
  c.window.end_minute = 23 * 60;
  c.window.weekday_mask = 1U << 0;
  const auto chosen = select_auxiliary(route, c, "UTC");
  ASSERT_EQ(chosen.size(), 3U);
  EXPECT_EQ(chosen[0].task_id, "t4");
  EXPECT_EQ(chosen[2].task_id, "t1");
  const auto corr = apply_majority_rule(chosen);
  EXPECT_EQ(corr.winner, MajorityClass::More);
  EXPECT_NEAR(corr.correction_s, (7.2 + 8.6) / 2.0, 1e-12);
  // The same window read in Sao Paulo time (three hours earlier) finds none.
  EXPECT_TRUE(select_auxiliary(route, c, "America/Sao_Paulo").empty());
}

TEST(Auxiliary, CriterionValidationAndNames) {
  AuxiliaryCriterion c;
  c.kind = CriterionKind::LatestN;
  c.latest_n = 0;
  EXPECT_THROW(validate_criterion(c), std::invalid_argument);
  c.kind = CriterionKind::TimeWindow;
  c.window.start_minute = 1440;
  EXPECT_THROW(validate_criterion(c), std::invalid_argument);
  c.window.start_minute = 0;
  c.window.month_mask = 0x1000;
  EXPECT_THROW(validate_criterion(c), std::invalid_argument);
  for (auto k : {CriterionKind::None, CriterionKind::LatestN, CriterionKind::All,
                 CriterionKind::TimeWindow}) {
    EXPECT_EQ(parse_criterion_kind(to_string(k)), k);
  }
  EXPECT_THROW(parse_criterion_kind("sometimes"), std::invalid_argument);
}

TEST(Auxiliary, NonFiniteDifTimeIsRejected) {
  std::vector<AuxiliaryRecord> r = {aux("a", 1, {}, {}, 1, std::nan(""))};
  EXPECT_THROW(apply_majority_rule(r), std::invalid_argument);
}

}  // namespace
}  // namespace punctual
