// Leadership of environments by PostgreSQL advisory locks (LeaderLock), on the server of the
// test run: one holder per environment, released with the holder's session.

#include <chrono>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include <punctual/store/LeaderLock.hpp>

#include "PgTestSupport.hpp"

namespace punctual::test {
namespace {

PgStoreConfig config_for(const TestDatabase& db) {
  PgStoreConfig config;
  config.conninfo = db.conninfo();
  config.connect_timeout_s = 2;
  return config;
}

TEST(LeaderLockTest, OneInstanceLeadsAnEnvironmentUntilItsSessionEnds) {
  PUNCTUAL_NEED_PG(shared);
  // Environment ids of this process only: other test processes share the server.
  const std::string a = "ha-a-" + shared->name(), b = "ha-b-" + shared->name();
  LeaderLock first(config_for(*shared), {a, b});
  ASSERT_TRUE(first.try_acquire()) << first.last_error();
  EXPECT_EQ(first.check(), Leadership::Held);
  EXPECT_GT(first.strength(), 0);

  LeaderLock second(config_for(*shared), {b});
  EXPECT_FALSE(second.try_acquire());
  EXPECT_EQ(second.last_error(), "held by another instance");
  LeaderLock other(config_for(*shared), {"ha-c-" + shared->name()});
  EXPECT_TRUE(other.try_acquire()) << other.last_error();  // another environment

  first.release();  // as a killed leader's session ends
  // The server lets the locks go when the closed session's backend has exited, a moment
  // after the client closed it: tried for at most 5 s.
  bool taken = second.try_acquire();
  for (int i = 0; i < 100 && !taken; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    taken = second.try_acquire();
  }
  EXPECT_TRUE(taken) << second.last_error();
  // Strictly stronger, also within the same second (a restarted leader must win over the
  // dead one it replaces).
  EXPECT_GT(second.strength(), first.strength());
  EXPECT_EQ(first.try_acquire(), false);            // b is second's now: all or none
  LeaderLock again(config_for(*shared), {a});
  EXPECT_TRUE(again.try_acquire()) << "a was left locked by the refused attempt";
}

TEST(LeaderLockTest, AnUnreachableServerIsUnknownNotLost) {
  PgStoreConfig config;
  config.conninfo = "host=127.0.0.1 port=1 dbname=none";
  config.connect_timeout_s = 1;
  LeaderLock lock(config, {"ha-x"});
  EXPECT_FALSE(lock.try_acquire());
  EXPECT_NE(lock.last_error().find("cannot connect"), std::string::npos) << lock.last_error();
  EXPECT_EQ(lock.check(), Leadership::Unknown);
}

TEST(LeaderLockTest, KeysDifferPerEnvironment) {
  EXPECT_NE(leader_lock_key("wh-a"), leader_lock_key("wh-b"));
  EXPECT_EQ(leader_lock_key("wh-a"), leader_lock_key("wh-a"));
  LeaderLock none(PgStoreConfig{}, {});
  ASSERT_EQ(none.keys().size(), 1u);
  EXPECT_EQ(none.keys()[0], leader_lock_key("*"));
  LeaderLock twice(PgStoreConfig{}, {"b", "a", "b"});
  EXPECT_EQ(twice.keys().size(), 2u);
}

}  // namespace
}  // namespace punctual::test
