// Child output prefixing (deploy/supervisor/line_prefixer.hpp).
#include <gtest/gtest.h>

#include "line_prefixer.hpp"

namespace avf::supervisor {
namespace {

TEST(LinePrefixer, PrefixesEveryCompleteLine) {
  LinePrefixer prefixer("[a] ");
  std::string out;
  prefixer.feed("one\ntwo\n\nthree", out);
  EXPECT_EQ(out, "[a] one\n[a] two\n[a] \n");
  prefixer.finish(out);
  EXPECT_EQ(out, "[a] one\n[a] two\n[a] \n[a] three\n");
}

TEST(LinePrefixer, JoinsALineSplitAcrossReads) {
  LinePrefixer prefixer("[b] ");
  std::string out;
  prefixer.feed("hel", out);
  prefixer.feed("lo wor", out);
  EXPECT_EQ(out, "");
  prefixer.feed("ld\nnext", out);
  EXPECT_EQ(out, "[b] hello world\n");
  prefixer.finish(out);
  prefixer.finish(out);  // a second finish adds nothing
  EXPECT_EQ(out, "[b] hello world\n[b] next\n");
}

TEST(LinePrefixer, CutsOverlongLinesAtTheLimit) {
  LinePrefixer prefixer("> ", 4);
  std::string out;
  prefixer.feed("abcdefghij\n", out);
  EXPECT_EQ(out, "> abcd\n> efgh\n> ij\n");
  out.clear();
  prefixer.feed("ab", out);
  prefixer.feed("cd\nxy\n", out);  // the newline right at the cut ends that line only
  EXPECT_EQ(out, "> abcd\n> xy\n");
}

}  // namespace
}  // namespace avf::supervisor
