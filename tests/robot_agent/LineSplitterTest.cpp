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

}  // namespace
}  // namespace punctual
