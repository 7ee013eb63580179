// escaped(): what a message may quote of its input.
#include <gtest/gtest.h>

#include <string>

#include "avf/core/escape.hpp"

namespace avf {
namespace {

TEST(Escaped, PrintableAsciiStaysTheRestIsHex) {
  EXPECT_EQ(escaped("k_n = 1500, \"ok\" ~!"), "k_n = 1500, \"ok\" ~!");
  EXPECT_EQ(escaped(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(escaped("\x1b[31mred\r\n\t\x7f"), "\\x1b[31mred\\x0d\\x0a\\x09\\x7f");
  EXPECT_EQ(escaped("\xff\xfe"), "\\xff\\xfe");
  EXPECT_EQ(escaped("gr\xc3\xbc\xc3\x9f"), "gr\\xc3\\xbc\\xc3\\x9f");  // UTF-8 is bytes too
  EXPECT_EQ(escaped("C:\\path"), "C:\\\\path");  // a backslash cannot pass for an escape
  EXPECT_EQ(escaped(""), "");
}

TEST(Escaped, LongTextIsCutAtACharacterBoundary) {
  EXPECT_EQ(escaped(std::string(80, 'a')), std::string(80, 'a'));
  EXPECT_EQ(escaped(std::string(81, 'a')), std::string(80, 'a') + "...");
  EXPECT_EQ(escaped(std::string(1'000'000, '\x01')).size(), 80u + 3u);
  // An escape that would not fit whole is left out, not cut in half.
  EXPECT_EQ(escaped(std::string(78, 'a') + "\x01", 80), std::string(78, 'a') + "...");
  EXPECT_EQ(escaped("abcdef", 3), "abc...");
  EXPECT_EQ(escaped("\x01\x02", 4), "\\x01...");
}

}  // namespace
}  // namespace avf
