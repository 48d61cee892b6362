#include <chrono>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include <punctual/dashboard/ClientQueue.hpp>

namespace punctual::dashboard {
namespace {

EventPtr event(std::uint64_t seq, const std::string& key) {
  auto e = std::make_shared<Event>();
  e->seq = seq;
  e->type = "robot";
  e->key = key;
  e->data = "{\"seq\":" + std::to_string(seq) + "}";
  return e;
}

TEST(ClientQueue, KeepsOnlyTheLatestEventOfEachKeyInSequenceOrder) {
  ClientQueue q(16);
  EXPECT_EQ(q.push(event(1, "robot/a")), 0u);
  EXPECT_EQ(q.push(event(2, "robot/b")), 0u);
  EXPECT_EQ(q.push(event(3, "robot/a")), 1u);  // supersedes seq 1
  EXPECT_EQ(q.size(), 2u);
  const Batch b = q.take(std::chrono::milliseconds(0));
  ASSERT_EQ(b.events.size(), 2u);
  EXPECT_EQ(b.events[0]->seq, 2u);
  EXPECT_EQ(b.events[1]->seq, 3u);
  EXPECT_FALSE(b.resync);
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_EQ(q.size(), 0u);
}

TEST(ClientQueue, AnOverflowEmptiesItAndAsksForASnapshot) {
  ClientQueue q(3);
  for (std::uint64_t i = 1; i <= 3; ++i) q.push(event(i, "outcome/" + std::to_string(i)));
  EXPECT_EQ(q.push(event(4, "outcome/4")), 4u);
  EXPECT_EQ(q.size(), 0u);
  q.push(event(5, "outcome/5"));
  const Batch b = q.take(std::chrono::milliseconds(0));
  EXPECT_TRUE(b.resync);
  ASSERT_EQ(b.events.size(), 1u);
  EXPECT_EQ(b.events[0]->seq, 5u);
  EXPECT_EQ(q.dropped(), 4u);
}

TEST(ClientQueue, StaysWithinItsCapacityWhateverIsPushed) {
  ClientQueue q(100);
  for (std::uint64_t i = 1; i <= 100000; ++i) {
    q.push(event(i, "robot/" + std::to_string(i % 1000)));
    ASSERT_LE(q.size(), 100u);
  }
  EXPECT_EQ(q.dropped() + q.size(), 100000u);
}

TEST(ClientQueue, TakeWaitsAtMostTheGivenTimeAndWakesOnAPush) {
  ClientQueue q(4);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(q.take(std::chrono::milliseconds(60)).events.empty());
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited, 0.05);
  EXPECT_LT(waited, 1.0);
  q.push(event(1, "k"));
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_EQ(q.take(std::chrono::seconds(5)).events.size(), 1u);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count(), 1.0);
}

TEST(ClientQueue, ClosedEndsTheStream) {
  ClientQueue q(4);
  q.close();
  EXPECT_TRUE(q.take(std::chrono::seconds(5)).closed);
  EXPECT_EQ(q.push(event(1, "k")), 0u);
  EXPECT_THROW(ClientQueue(0), std::invalid_argument);
}

}  // namespace
}  // namespace punctual::dashboard
