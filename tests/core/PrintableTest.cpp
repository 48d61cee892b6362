#include <string>

#include <gtest/gtest.h>

#include <punctual/core/Printable.hpp>

namespace punctual {
namespace {

// True when `s` holds no byte a terminal or a log reader could take for a control.
bool one_plain_line(const std::string& s) {
  for (unsigned char c : s) {
    if (c < 0x20 || c == 0x7f) return false;
  }
  return true;
}

TEST(Printable, PlainTextIsKept) {
  EXPECT_EQ(printable("robot-1 task_42"), "robot-1 task_42");
  EXPECT_EQ(printable(""), "");
  EXPECT_EQ(printable("entrepôt-Ä 倉庫 🤖"), "entrepôt-Ä 倉庫 🤖");
}

TEST(Printable, QuotesBackslashesAndLineBreaksAreEscaped) {
  EXPECT_EQ(printable("a\"b"), "a\\\"b");
  EXPECT_EQ(printable("a\\b"), "a\\\\b");
  EXPECT_EQ(printable("a\nb\rc\td"), "a\\nb\\rc\\td");
}

TEST(Printable, ATerminalEscapeSequenceBecomesVisibleText) {
  const std::string forged = "t1\" field=x\nevent=rejected \x1b[2J\x1b]0;title\x07";
  const std::string shown = printable(forged);
  EXPECT_EQ(shown, "t1\\\" field=x\\nevent=rejected \\x1b[2J\\x1b]0;title\\x07");
  EXPECT_TRUE(one_plain_line(shown));
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(printable("\x7f"), "\\x7f");
}

TEST(Printable, C1ControlsSeparatorsAndBidiOverridesAreEscaped) {
  EXPECT_EQ(printable("\xc2\x9b" "2J"), "\\xc2\\x9b2J");  // U+009B, CSI on some terminals
  EXPECT_EQ(printable("a\xe2\x80\xa8" "b"), "a\\xe2\\x80\\xa8b");  // U+2028
  EXPECT_EQ(printable("\xe2\x80\xae" "txt"), "\\xe2\\x80\\xaetxt");  // U+202E
}

TEST(Printable, BytesThatAreNotUtf8AreEscapedOneByOne) {
  EXPECT_EQ(printable("a\xff" "b"), "a\\xffb");
  EXPECT_EQ(printable("\xc3"), "\\xc3");                   // truncated sequence
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");          // overlong '/'
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  EXPECT_EQ(printable("\xf4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80");  // past U+10FFFF
  EXPECT_EQ(printable("\xc3" "A"), "\\xc3A");
}

TEST(Printable, EveryByteValueGivesOnePlainLine) {
  std::string all;
  for (int c = 0; c < 256; ++c) all += static_cast<char>(c);
  EXPECT_TRUE(one_plain_line(printable(all)));
  EXPECT_TRUE(one_plain_line(printable(all + all.substr(128) + "\xe2\x80")));
}

}  // namespace
}  // namespace punctual
