#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <punctual/dds/DdsDispatcher.hpp>

namespace punctual {
namespace {

using std::chrono::milliseconds;

TEST(Dispatcher, ThreadModeRunsJobsInOrderOneAtATime) {
  DdsDispatcher dispatcher;
  std::vector<int> order;
  std::atomic<int> concurrent{0};
  std::atomic<int> max_concurrent{0};
  auto job = [&](int i) {
    return [&, i] {
      const int now = ++concurrent;
      max_concurrent = std::max(max_concurrent.load(), now);
      order.push_back(i);
      --concurrent;
    };
  };
  std::thread a([&] { for (int i = 0; i < 500; ++i) dispatcher.post(job(i)); });
  std::thread b([&] { for (int i = 500; i < 1000; ++i) dispatcher.post(job(i)); });
  a.join();
  b.join();
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
  ASSERT_EQ(order.size(), 1000u);
  EXPECT_EQ(max_concurrent.load(), 1);
  // Per producer, arrival order is kept.
  int last_a = -1;
  int last_b = 499;
  for (int v : order) {
    if (v < 500) {
      EXPECT_GT(v, last_a);
      last_a = v;
    } else {
      EXPECT_GT(v, last_b);
      last_b = v;
    }
  }
  EXPECT_EQ(dispatcher.delivered(), 1000u);
}

TEST(Dispatcher, InlineModeSerialisesConcurrentPosters) {
  DdsDispatcher dispatcher(DeliveryMode::Inline);
  std::atomic<int> concurrent{0};
  std::atomic<int> max_concurrent{0};
  int total = 0;
  auto work = [&] {
    for (int i = 0; i < 2000; ++i) {
      dispatcher.post([&] {
        const int now = ++concurrent;
        max_concurrent = std::max(max_concurrent.load(), now);
        ++total;
        --concurrent;
      });
    }
  };
  std::thread a(work);
  std::thread b(work);
  a.join();
  b.join();
  EXPECT_EQ(total, 4000);
  EXPECT_EQ(max_concurrent.load(), 1);
}

TEST(Dispatcher, ThrowingCallbackIsCountedAndReported) {
  std::vector<std::string> errors;
  DdsDispatcher dispatcher(DeliveryMode::DispatchThread,
                           [&](const std::string& what) { errors.push_back(what); });
  int ran = 0;
  dispatcher.post([] { throw std::runtime_error("boom"); });
  dispatcher.post([&] { ++ran; });
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
  EXPECT_EQ(ran, 1);
  EXPECT_EQ(dispatcher.failures(), 1u);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "boom");
}

TEST(Dispatcher, JobsAfterStopAreDropped) {
  DdsDispatcher dispatcher;
  dispatcher.stop();
  int ran = 0;
  dispatcher.post([&] { ++ran; });
  EXPECT_TRUE(dispatcher.wait_idle(milliseconds(100)));
  EXPECT_EQ(ran, 0);
}

}  // namespace
}  // namespace punctual

namespace punctual {
namespace {

TEST(Dispatcher, StopFromInsideACallbackDoesNotDeadlock) {
  for (DeliveryMode mode : {DeliveryMode::DispatchThread, DeliveryMode::Inline}) {
    DdsDispatcher dispatcher(mode);
    std::atomic<bool> stopped{false};
    dispatcher.post([&] {
      dispatcher.stop();
      stopped = true;
    });
    ASSERT_TRUE(dispatcher.wait_idle(std::chrono::milliseconds(5000)));
    EXPECT_TRUE(stopped.load());
    int ran = 0;
    dispatcher.post([&] { ++ran; });
    EXPECT_EQ(ran, 0);
  }
}


// ---- two lanes: progress coalesced per robot, lifecycle events first --------------------

// Blocks the dispatch thread in a first job until released, so that what is posted
// meanwhile queues up.
class Gate {
 public:
  void hold(DdsDispatcher& d) {
    d.post([this] {
      std::unique_lock<std::mutex> lock(mutex_);
      entered_ = true;
      cv_.notify_all();
      cv_.wait(lock, [this] { return open_; });
    });
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [this] { return entered_; });
  }
  void open() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      open_ = true;
    }
    cv_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool entered_ = false;
  bool open_ = false;
};

TEST(Dispatcher, GoalPostedAfterTenThousandProgressSamplesRunsBeforeThem) {
  DdsDispatcher dispatcher;
  Gate gate;
  gate.hold(dispatcher);
  std::vector<std::string> order;
  for (int i = 0; i < 10000; ++i) {
    const std::string robot = "robot-" + std::to_string(i % 1000);
    dispatcher.post_latest(robot, [&order, i] { order.push_back("p" + std::to_string(i)); });
  }
  dispatcher.post("robot-goal", [&order] { order.push_back("goal"); });
  gate.open();
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
  ASSERT_FALSE(order.empty());
  EXPECT_EQ(order.front(), "goal");
  // Only the latest sample of each of the 1,000 robots ran.
  EXPECT_EQ(order.size(), 1001u);
  EXPECT_EQ(dispatcher.coalesced(), 9000u);
  EXPECT_EQ(order.back(), "p9999");
}

TEST(Dispatcher, ProgressLaneStaysBoundedByItsRobots) {
  DdsDispatcher dispatcher(DeliveryMode::DispatchThread, {}, DispatcherLimits{64, 100});
  Gate gate;
  gate.hold(dispatcher);
  std::atomic<int> ran{0};
  for (int i = 0; i < 20000; ++i) {
    dispatcher.post_latest("robot-" + std::to_string(i % 150), [&ran] { ++ran; });
    ASSERT_LE(dispatcher.queued(), 100u);
  }
  // 100 robots wait with their latest sample; the samples of 50 more were dropped, counted.
  EXPECT_EQ(dispatcher.queued(), 100u);
  EXPECT_EQ(dispatcher.dropped(), 20000u / 150u * 50u + (20000u % 150u > 100u ? 20000u % 150u - 100u : 0u));
  gate.open();
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
  EXPECT_EQ(ran.load(), 100);
}

TEST(Dispatcher, FullOrderedLaneMakesThePosterWaitAndDropsNothing) {
  DdsDispatcher dispatcher(DeliveryMode::DispatchThread, {}, DispatcherLimits{16, 16});
  Gate gate;
  gate.hold(dispatcher);
  std::vector<int> order;
  std::atomic<int> posted{0};
  std::thread poster([&] {
    for (int i = 0; i < 100; ++i) {
      dispatcher.post("robot-1", [&order, i] { order.push_back(i); });
      ++posted;
    }
  });
  // The poster stops at the bound while the dispatch thread is held.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (dispatcher.ordered_waits() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(1));
  }
  EXPECT_EQ(dispatcher.ordered_waits(), 1u);
  EXPECT_EQ(posted.load(), 16);
  EXPECT_LE(dispatcher.queued(), 16u);
  gate.open();
  poster.join();
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
  ASSERT_EQ(order.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
}

TEST(Dispatcher, OneRobotsQueuedProgressRunsBeforeItsNextLifecycleEvent) {
  DdsDispatcher dispatcher;
  Gate gate;
  gate.hold(dispatcher);
  std::vector<std::string> order;
  dispatcher.post_latest("a", [&order] { order.push_back("a-progress-1"); });
  dispatcher.post_latest("b", [&order] { order.push_back("b-progress"); });
  dispatcher.post_latest("a", [&order] { order.push_back("a-progress-2"); });
  dispatcher.post("a", [&order] { order.push_back("a-goal"); });
  dispatcher.post_latest("a", [&order] { order.push_back("a-progress-3"); });
  gate.open();
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
  const std::vector<std::string> expected = {"a-progress-2", "a-goal", "b-progress",
                                             "a-progress-3"};
  EXPECT_EQ(order, expected);
}

TEST(Dispatcher, InlineModeRunsProgressAtOnce) {
  DdsDispatcher dispatcher(DeliveryMode::Inline);
  int ran = 0;
  dispatcher.post_latest("a", [&ran] { ++ran; });
  dispatcher.post_latest("a", [&ran] { ++ran; });
  EXPECT_EQ(ran, 2);
  EXPECT_EQ(dispatcher.coalesced(), 0u);
}

// Waits (at most 5 s) until `done` holds; false on timeout.
template <typename Done>
bool wait_until(Done done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(milliseconds(1));
  }
  return true;
}

TEST(Dispatcher, OrderedJobPostedWhileProgressLingersRunsAtOnceAndFirst) {
  DispatcherLimits limits;
  limits.progress_linger = std::chrono::seconds(30);
  DdsDispatcher dispatcher(DeliveryMode::DispatchThread, {}, limits);
  std::mutex mutex;
  std::vector<std::string> order;
  auto record = [&](std::string what) {
    return [&, what] {
      std::lock_guard<std::mutex> lock(mutex);
      order.push_back(what);
    };
  };
  // Once idle after a job, the dispatch thread sleeps (wait_idle returns when it waits).
  dispatcher.post([] {});
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
  const std::uint64_t woken = dispatcher.wakeups();
  dispatcher.post_latest("a", record("a-progress"));
  // The thread woke for the progress job and lingers (30 s) collecting more.
  ASSERT_TRUE(wait_until([&] { return dispatcher.wakeups() == woken + 1; }));
  EXPECT_EQ(dispatcher.delivered(), 1u);
  dispatcher.post_latest("b", record("b-progress"));
  const auto posted = std::chrono::steady_clock::now();
  dispatcher.post(record("goal"));
  ASSERT_TRUE(wait_until([&] { return dispatcher.delivered() == 4; }));
  EXPECT_LT(std::chrono::steady_clock::now() - posted, std::chrono::seconds(5));
  const std::vector<std::string> expected = {"goal", "a-progress", "b-progress"};
  std::lock_guard<std::mutex> lock(mutex);
  EXPECT_EQ(order, expected);
}

TEST(Dispatcher, ProgressPostedOneByOneWakesTheThreadOncePerLinger) {
  DispatcherLimits limits;
  limits.progress_linger = milliseconds(50);
  DdsDispatcher dispatcher(DeliveryMode::DispatchThread, {}, limits);
  std::atomic<int> ran{0};
  // Samples 200 us apart, as a fleet's progress arrives: without the linger the idle thread
  // wakes for each of them.
  const int samples = 400;
  for (int i = 0; i < samples; ++i) {
    dispatcher.post_latest("robot-" + std::to_string(i), [&ran] { ++ran; });
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
  EXPECT_EQ(ran.load(), samples);
  EXPECT_GE(dispatcher.wakeups(), 1u);
  EXPECT_LE(dispatcher.wakeups(), static_cast<std::uint64_t>(samples / 8));
}

TEST(Dispatcher, WithoutLingerProgressRunsAtOnce) {
  DispatcherLimits limits;
  limits.progress_linger = std::chrono::microseconds(0);
  DdsDispatcher dispatcher(DeliveryMode::DispatchThread, {}, limits);
  std::atomic<int> ran{0};
  dispatcher.post([] {});
  ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));  // the thread now sleeps
  const std::uint64_t woken = dispatcher.wakeups();
  for (int i = 0; i < 20; ++i) {
    dispatcher.post_latest("robot", [&ran] { ++ran; });
    ASSERT_TRUE(dispatcher.wait_idle(milliseconds(5000)));
    EXPECT_EQ(ran.load(), i + 1);
  }
  EXPECT_EQ(dispatcher.wakeups(), woken + 20u);
}

TEST(Dispatcher, ZeroLimitsAreRefused) {
  EXPECT_THROW(DdsDispatcher(DeliveryMode::DispatchThread, {}, DispatcherLimits{0, 1}),
               std::invalid_argument);
  EXPECT_THROW(DdsDispatcher(DeliveryMode::DispatchThread, {}, DispatcherLimits{1, 0}),
               std::invalid_argument);
  EXPECT_THROW(DdsDispatcher(DeliveryMode::DispatchThread, {},
                             DispatcherLimits{1, 1, std::chrono::microseconds(-1)}),
               std::invalid_argument);
}

}  // namespace
}  // namespace punctual
