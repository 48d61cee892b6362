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

}  // namespace
}  // namespace punctual::test
