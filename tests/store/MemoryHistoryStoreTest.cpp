// MemoryHistoryStore beyond the HistoryStore contract: forgetting ended tasks, which the
// write-behind store does each time its queue runs dry, costs what is forgotten, not what is
// kept (it walked and sorted every task row each time: at 1,000 robots, 20,000 remembered
// tasks, the writer thread spent most of its time there, holding the store's lock).

#include <punctual/store/MemoryHistoryStore.hpp>

#include <chrono>
#include <string>

#include <gtest/gtest.h>

#include <punctual/core/Outcome.hpp>

#include "StoreTestData.hpp"

namespace punctual::test {
namespace {

RouteKey the_route() { return route("w", named("dock", 0.0, 0.0), named("shelf", 10.0, 0.0)); }

void start_and_abandon(MemoryHistoryStore& store, int i) {
  const std::string id = "t-" + std::to_string(i);
  ASSERT_TRUE(store.start_task(started(id, the_route(), 1.7e9 + i, 130.0)));
  ASSERT_TRUE(store.abandon_task(id));
}

TEST(MemoryHistoryStore, ForgettingTheOldestEndedTasksCostsWhatItForgets) {
  constexpr int kKeep = 20000;  // WriteBehindConfig::remembered_tasks, the default
  MemoryHistoryStore store;
  for (int i = 0; i < kKeep; ++i) start_and_abandon(store, i);
  ASSERT_TRUE(store.start_task(started("open", the_route(), 1.6e9, 130.0)));
  EXPECT_EQ(store.forget_ended(kKeep), 0u);

  // One task ends, the ended ones are trimmed back to kKeep: 500 times.
  constexpr int kMore = 500;
  const auto began = std::chrono::steady_clock::now();
  for (int i = kKeep; i < kKeep + kMore; ++i) {
    start_and_abandon(store, i);
    ASSERT_EQ(store.forget_ended(kKeep), 1u);
  }
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  // A few ms; walking and sorting the 20,000 rows each time took 53 ms a call on a loaded
  // host (2,000 calls: 105 s).
  EXPECT_LT(took_s, 0.5) << "forgetting walked the rows it keeps";

  EXPECT_EQ(store.sizes().tasks, static_cast<std::size_t>(kKeep) + 1);
  EXPECT_FALSE(store.task("t-0")) << "the oldest ended tasks go first";
  EXPECT_FALSE(store.task("t-" + std::to_string(kMore - 1)));
  EXPECT_TRUE(store.task("t-" + std::to_string(kMore)));
  EXPECT_TRUE(store.task("t-" + std::to_string(kKeep + kMore - 1)));
  EXPECT_TRUE(store.task("open")) << "open tasks are never forgotten, however old";
}

TEST(MemoryHistoryStore, ATaskAbandonedThenFinishedIsForgottenOnce) {
  MemoryHistoryStore store;
  const TaskStarted s = started("a", the_route(), 1.7e9, 130.0);
  ASSERT_TRUE(store.start_task(s));
  ASSERT_TRUE(store.abandon_task("a"));
  // A completed finish that comes after the task was abandoned (its agent came back).
  const TaskResult r = result_of(s, 40.0, 100.0);
  ASSERT_TRUE(store.finish_task(r, book_outcome(r, std::nullopt), MatchingRule{}));
  start_and_abandon(store, 1);
  EXPECT_EQ(store.forget_ended(1), 1u);
  EXPECT_FALSE(store.task("a"));
  EXPECT_TRUE(store.task("t-1"));
  EXPECT_EQ(store.forget_ended(0), 1u);
  EXPECT_EQ(store.sizes().tasks, 0u);
}

// The per-trip cap at insert (store.auxiliary_max_per_trip in the write-behind copy): set on
// a store holding more, it trims at once; each insert then drops the trip's oldest (by
// started_at, then task id), whatever order the records come in; the next retention pass
// reports what the cap dropped since the last one.
TEST(MemoryHistoryStore, TheAuxiliaryCapKeepsEachTripsLatestAtEveryInsert) {
  MemoryHistoryStore store;
  const RouteKey r = the_route();
  for (int i = 0; i < 30; ++i) {
    ASSERT_TRUE(store.add_auxiliary(
        auxiliary("a-" + std::to_string(i), "w", r.home, r.goal, 1.7e9 + 10.0 * i, 1, 1.0),
        MatchingRule{}));
  }
  store.set_auxiliary_max_per_trip(5);
  EXPECT_EQ(store.sizes().auxiliary, 5u);
  // Older than the 5 kept: dropped as it comes; a tie with the newest and a smaller task id
  // ranks first, and pushes the oldest out.
  ASSERT_TRUE(store.add_auxiliary(auxiliary("old", "w", r.home, r.goal, 1.0e9, 1, 1.0),
                                  MatchingRule{}));
  ASSERT_TRUE(store.add_auxiliary(auxiliary("a-00", "w", r.home, r.goal, 1.7e9 + 290.0, 1, 1.0),
                                  MatchingRule{}));
  EXPECT_EQ(store.sizes().auxiliary, 5u);
  AuxiliaryCriterion all;
  all.kind = CriterionKind::All;
  EXPECT_EQ(ids(store.auxiliary_records(r, MatchingRule{}, all)),
            (std::vector<std::string>{"a-00", "a-29", "a-28", "a-27", "a-26"}));
  EXPECT_EQ(store.apply_auxiliary_retention(AuxiliaryRetention{}), 25 + 2);
  EXPECT_EQ(store.apply_auxiliary_retention(AuxiliaryRetention{}), 0);
  EXPECT_THROW(store.set_auxiliary_max_per_trip(0), std::invalid_argument);
  store.set_auxiliary_max_per_trip(std::nullopt);
  ASSERT_TRUE(store.add_auxiliary(auxiliary("b", "w", r.home, r.goal, 1.0e9, 1, 1.0),
                                  MatchingRule{}));
  EXPECT_EQ(store.sizes().auxiliary, 6u);
}

}  // namespace
}  // namespace punctual::test
