#include <gtest/gtest.h>

#include <punctual/dashboard/Sse.hpp>

namespace punctual::dashboard {
namespace {

TEST(Sse, AnEventHasItsIdTypeAndOneDataLinePerLine) {
  EXPECT_EQ(sse_event(7, "robot", "{\"a\":1}"), "id: 7\nevent: robot\ndata: {\"a\":1}\n\n");
  EXPECT_EQ(sse_event(8, "x", "a\nb\r\nc\rd"), "id: 8\nevent: x\ndata: a\ndata: b\ndata: c\ndata: d\n\n");
  // A line break in the type cannot start a field of its own.
  EXPECT_EQ(sse_event(9, "ro\nbot", ""), "id: 9\nevent: robot\ndata: \n\n");
}

TEST(Sse, CommentsAndRetry) {
  EXPECT_EQ(sse_comment("keep-alive"), ": keep-alive\n\n");
  EXPECT_EQ(sse_comment("a\nid: 5"), ": a\n\n");
  EXPECT_EQ(sse_retry(2000), "retry: 2000\n\n");
}

TEST(Sse, LastEventIdIsADecimalSequenceNumber) {
  EXPECT_EQ(parse_last_event_id("42"), 42u);
  EXPECT_EQ(parse_last_event_id(" 42 "), 42u);
  EXPECT_EQ(parse_last_event_id("0"), 0u);
  EXPECT_EQ(parse_last_event_id("18446744073709551615"), 18446744073709551615ull);
  EXPECT_FALSE(parse_last_event_id("18446744073709551616"));  // overflows
  EXPECT_FALSE(parse_last_event_id(""));
  EXPECT_FALSE(parse_last_event_id("-1"));
  EXPECT_FALSE(parse_last_event_id("12abc"));
  EXPECT_FALSE(parse_last_event_id("0x10"));
}

}  // namespace
}  // namespace punctual::dashboard
