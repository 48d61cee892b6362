#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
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

}  // namespace
}  // namespace punctual
