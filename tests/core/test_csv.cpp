// csv::read: numbers are decimal numbers only, every error names the file's own line,
// a message never carries the raw bytes of the input, and the file's size and row count
// are bounded.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "avf/core/csv.hpp"

namespace avf::csv {
namespace {

namespace fs = std::filesystem;

class CsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("avf_csv_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& text) {
    const auto f = dir_ / "in.csv";
    std::ofstream(f, std::ios::binary) << text;
    return f;
  }
  // The message of the CsvError read() throws, or "accepted".
  std::string error_of(const std::string& text, const ReadLimits& limits = {}) {
    try {
      read(write(text), {"a", "b"}, limits);
    } catch (const CsvError& e) {
      return e.what();
    }
    return "accepted";
  }

  fs::path dir_;
};

TEST_F(CsvTest, ANumberIsADecimalNumberOnly) {
  for (const char* cell : {"0x10", "0X1p3", "1e", "--1", "1.2.3", "inf", "-infinity", "nan", "1 2", "e5", ".",
                           "+-1", "1e+", "0b101", "12abc"}) {
    const std::string m = error_of(std::string("a,b\n1,") + cell + "\n");
    EXPECT_NE(m.find("is not a decimal number"), std::string::npos) << cell << ": " << m;
    EXPECT_NE(m.find("line 2, column 'b'"), std::string::npos) << cell << ": " << m;
  }
  const auto t = read(write("a,b\n1,-2.5\n+3,.5\n5.,1e-3\n 7 ,2E+4\n-0,00012\n"), {"a", "b"});
  ASSERT_EQ(t.rows.size(), 5u);
  EXPECT_EQ(t.rows[0][1], -2.5);
  EXPECT_EQ(t.rows[1][0], 3.0);
  EXPECT_EQ(t.rows[1][1], 0.5);
  EXPECT_EQ(t.rows[2][0], 5.0);
  EXPECT_EQ(t.rows[2][1], 1e-3);
  EXPECT_EQ(t.rows[3][0], 7.0);
  EXPECT_EQ(t.rows[3][1], 2e4);
  EXPECT_EQ(t.rows[4][1], 12.0);  // leading zeros are decimal, not octal
  // Finite decimal numbers too large for a double are refused as not finite.
  EXPECT_NE(error_of("a,b\n1,1e999\n").find("not finite"), std::string::npos);
}

TEST_F(CsvTest, EveryRowKnowsItsLineInTheFile) {
  // Comments and blank lines count: the numbers are the file's lines, as an editor shows.
  const auto t = read(write("# a comment\n\na,b\n1,2\n\n# another\n3,4\r\n"), {"a", "b"});
  ASSERT_EQ(t.rows.size(), 2u);
  ASSERT_EQ(t.lines.size(), 2u);
  EXPECT_EQ(t.lines[0], 4u);
  EXPECT_EQ(t.lines[1], 7u);
  EXPECT_NE(error_of("# c\n\na,b\n1,2\n\n1,x\n").find("line 6"), std::string::npos);
  EXPECT_NE(error_of("a,b\n1,2,3\n").find("line 2: 3 values, the header has 2"), std::string::npos);
}

TEST_F(CsvTest, MessagesEscapeBinaryInputAndStayShort) {
  const std::string m = error_of(std::string("a,b\n1,\x01\xff\x1b[31mred\n"));
  EXPECT_NE(m.find("'\\x01\\xff\\x1b[31mred'"), std::string::npos) << m;
  for (unsigned char c : m) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "byte " << int(c) << " in: " << m;
  const std::string long_cell(10000, 'z');
  const std::string l = error_of("a,b\n1," + long_cell + "\n");
  EXPECT_LT(l.size(), 300u) << l;
  EXPECT_NE(l.find("zzz..."), std::string::npos) << l;
  // A header with binary names: escaped too.
  const std::string h = error_of(std::string("a,\xfe\xfd\n1,2\n"));
  EXPECT_NE(h.find("missing column 'b'"), std::string::npos) << h;
  EXPECT_NE(h.find("\\xfe\\xfd"), std::string::npos) << h;
  for (unsigned char c : h) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "byte " << int(c) << " in: " << h;
}

TEST_F(CsvTest, SizeAndRowsAreBounded) {
  std::string text = "a,b\n";
  for (int k = 0; k < 100; ++k) text += std::to_string(k) + ",1\n";
  EXPECT_EQ(read(write(text), {"a", "b"}, {.max_bytes = text.size(), .max_rows = 100}).rows.size(), 100u);
  const std::string big = error_of(text, {.max_bytes = 200});
  EXPECT_NE(big.find("bytes, more than the 200 bytes this reader accepts"), std::string::npos) << big;
  const std::string rows = error_of(text, {.max_rows = 99});
  EXPECT_NE(rows.find("line 101: more than 99 data rows"), std::string::npos) << rows;
  // The defaults are documented bounds, not unlimited.
  const ReadLimits d;
  EXPECT_EQ(d.max_bytes, std::size_t{256} << 20);
  EXPECT_EQ(d.max_rows, 2'000'000u);
}

TEST_F(CsvTest, ParseDecimalIsTheSameRule) {
  double v = 0;
  EXPECT_TRUE(parse_decimal("  -12.5e1 ", v));
  EXPECT_EQ(v, -125.0);
  EXPECT_FALSE(parse_decimal("0x10", v));
  EXPECT_FALSE(parse_decimal("", v));
  EXPECT_FALSE(parse_decimal("   ", v));
  EXPECT_FALSE(parse_decimal("1e400", v));  // not finite
}

}  // namespace
}  // namespace avf::csv
