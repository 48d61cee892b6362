#include "app/AgentRunner.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace punctual {
namespace {

TEST(LineSplitterTest, SplitsChunksIntoLines) {
  LineSplitter s;
  std::vector<std::string> lines;
  auto add = [&](const std::string& l) { lines.push_back(l); };
  const std::string a = "{\"a\":1}\n{\"b\"";
  const std::string b = ":2}\r\n\npartial";
  s.feed(a.data(), a.size(), add);
  ASSERT_EQ(lines.size(), 1u);
  s.feed(b.data(), b.size(), add);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "{\"a\":1}");
  EXPECT_EQ(lines[1], "{\"b\":2}");  // CR dropped
  EXPECT_EQ(lines[2], "");
  s.finish(add);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[3], "partial");
  s.finish(add);
  EXPECT_EQ(lines.size(), 4u);
}

TEST(LineSplitterTest, ALineOverTheLimitIsReportedAndTheNextOneStillComes) {
  LineSplitter s(64);
  std::vector<std::string> lines;
  std::vector<std::size_t> overlong;
  auto add = [&](const std::string& l) { lines.push_back(l); };
  auto too_long = [&](std::size_t n) { overlong.push_back(n); };
  const std::string at_limit(64, 'a');
  const std::string chunk(1000, 'x');
  s.feed((at_limit + "\n").data(), at_limit.size() + 1, add, too_long);
  for (int i = 0; i < 50; ++i) s.feed(chunk.data(), chunk.size(), add, too_long);  // no newline
  const std::string tail = "yy\n{\"ok\":1}\n";
  s.feed(tail.data(), tail.size(), add, too_long);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], at_limit);
  EXPECT_EQ(lines[1], "{\"ok\":1}");
  ASSERT_EQ(overlong.size(), 1u);
  EXPECT_EQ(overlong[0], 50 * chunk.size() + 2);
  // An over-long line cut by the end of input is reported too.
  for (int i = 0; i < 2; ++i) s.feed(chunk.data(), chunk.size(), add, too_long);
  s.finish(add, too_long);
  ASSERT_EQ(overlong.size(), 2u);
  EXPECT_EQ(overlong[1], 2 * chunk.size());
}

TEST(LineSplitterTest, ALongLineInManyReadsComesOutWhole) {
  // 8 MB in 4 KB reads (each read searches only its own bytes for the newline).
  LineSplitter s(16u << 20);
  std::size_t got = 0;
  auto add = [&](const std::string& l) { got += l.size(); };
  const std::string chunk(4096, 'z');
  for (int i = 0; i < 2048; ++i) s.feed(chunk.data(), chunk.size(), add);
  s.feed("\n", 1, add);
  EXPECT_EQ(got, 2048u * 4096u);
}

}  // namespace
}  // namespace punctual
