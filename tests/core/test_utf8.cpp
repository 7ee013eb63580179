// first_utf8_error(): the check a URDF passes before TinyXML reads it (finding 11).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "avf/core/utf8.hpp"

namespace avf {
namespace {

// An oracle written the other way round: decode the bits, then ask whether the code
// point is a scalar value whose shortest encoding is exactly these bytes.
bool oracle_valid_sequence(const std::vector<unsigned char>& b) {
  const std::size_t n = b.size();
  const unsigned char lead = b[0];
  std::size_t want = lead < 0x80 ? 1 : (lead >> 5) == 0x6 ? 2 : (lead >> 4) == 0xe ? 3 : (lead >> 3) == 0x1e ? 4 : 0;
  if (want != n) return false;
  if (n == 1) return lead != 0;
  std::uint32_t cp = lead & (0x7f >> n);
  for (std::size_t k = 1; k < n; ++k) {
    if ((b[k] & 0xc0) != 0x80) return false;
    cp = (cp << 6) | (b[k] & 0x3f);
  }
  const std::size_t shortest = cp < 0x80 ? 1 : cp < 0x800 ? 2 : cp < 0x10000 ? 3 : 4;
  return shortest == n && !(cp >= 0xd800 && cp <= 0xdfff) && cp <= 0x10ffff;
}

// The whole text: sequence after sequence, each as long as its lead byte's bit pattern says.
bool oracle_valid_text(const std::vector<unsigned char>& b) {
  std::size_t i = 0;
  while (i < b.size()) {
    const unsigned char lead = b[i];
    const std::size_t n = lead < 0x80 ? 1 : (lead >> 5) == 0x6 ? 2 : (lead >> 4) == 0xe ? 3 : (lead >> 3) == 0x1e ? 4 : 0;
    if (n == 0 || i + n > b.size()) return false;
    if (!oracle_valid_sequence(std::vector<unsigned char>(b.begin() + static_cast<std::ptrdiff_t>(i),
                                                          b.begin() + static_cast<std::ptrdiff_t>(i + n))))
      return false;
    i += n;
  }
  return true;
}

std::string bytes(const std::vector<unsigned char>& b) { return std::string(b.begin(), b.end()); }

TEST(Utf8, AsciiAndWellFormedTextPass) {
  EXPECT_FALSE(first_utf8_error(""));
  EXPECT_FALSE(first_utf8_error("<robot name=\"miro\"/>\n\t"));
  EXPECT_FALSE(first_utf8_error("gr\xc3\xbc\xc3\x9f \xe2\x82\xac \xf0\x9f\xa4\x96"));  // ü ß € and a 4-byte emoji
  EXPECT_FALSE(first_utf8_error("\xef\xbb\xbf<robot/>"));                            // a byte-order mark
  EXPECT_FALSE(first_utf8_error("\xf4\x8f\xbf\xbf"));                                 // U+10FFFF, the last
}

// "OFFSET: REASON" of the first error, or "(valid)".
std::string error_of(std::string_view text) {
  const auto e = first_utf8_error(text);
  return e ? std::to_string(e->offset) + ": " + e->reason : "(valid)";
}

TEST(Utf8, TheFirstBadByteIsNamedWithItsOffset) {
  EXPECT_EQ(error_of(std::string("ab\0c", 4)), "2: a NUL byte");
  // Finding 11's input ended like this: 0xf5 would lead a 4-byte sequence above U+10FFFF.
  EXPECT_EQ(error_of("<robot>\xc0\xf5\xcb"), "7: byte 0xc0 cannot start a UTF-8 sequence");
  EXPECT_EQ(error_of("abc\xe2\x82"), "3: the text ends inside the 3-byte sequence that byte 0xe2 starts");
  EXPECT_EQ(error_of("x\xe2\x28\xa1"), "1: byte 0x28 at offset 2 cannot follow 0xe2 in a UTF-8 sequence");
  EXPECT_EQ(error_of("\xed\xa0\x80"), "0: byte 0xa0 at offset 1 cannot follow 0xed in a UTF-8 sequence");  // U+D800
  EXPECT_EQ(error_of("ok\xe0\x80\xaf"), "2: byte 0x80 at offset 3 cannot follow 0xe0 in a UTF-8 sequence");  // overlong '/'
  EXPECT_EQ(error_of("\xf4\x90\x80\x80"), "0: byte 0x90 at offset 1 cannot follow 0xf4 in a UTF-8 sequence");  // U+110000
  EXPECT_EQ(error_of("\x80"), "0: byte 0x80 cannot start a UTF-8 sequence");  // a lone continuation byte
}

// Every 1- and 2-byte sequence, and every lead with every second byte and the edge values
// of the rest for 3 and 4 bytes: the check agrees with the decoding oracle on each.
TEST(Utf8, AgreesWithADecodingOracleOnEverySequenceShape) {
  // The second byte takes every value (it carries the lead's own range); the later ones
  // only need the edges of 80..BF.
  const std::vector<unsigned char> edges{0x00, 0x7f, 0x80, 0xbf, 0xc0, 0xff};
  std::size_t checked = 0, disagreements = 0;
  auto check = [&](const std::vector<unsigned char>& b) {
    ++checked;
    if (!oracle_valid_text(b) != static_cast<bool>(first_utf8_error(bytes(b)))) {
      if (++disagreements <= 5) ADD_FAILURE() << "disagrees on " << testing::PrintToString(b);
    }
  };
  for (int a = 0; a < 256; ++a) {
    check({static_cast<unsigned char>(a)});
    for (int b = 0; b < 256; ++b) {
      check({static_cast<unsigned char>(a), static_cast<unsigned char>(b)});
      for (unsigned char c : edges) {
        check({static_cast<unsigned char>(a), static_cast<unsigned char>(b), c});
        for (unsigned char d : edges) check({static_cast<unsigned char>(a), static_cast<unsigned char>(b), c, d});
      }
    }
  }
  EXPECT_EQ(disagreements, 0u);
  EXPECT_EQ(checked, 256u + 256u * 256u * (1 + edges.size() * (1 + edges.size())));
}

}  // namespace
}  // namespace avf
