#include "avf/core/utf8.hpp"

#include <cstdint>
#include <cstdio>

namespace avf {
namespace {

std::string hex(unsigned char byte) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02x", static_cast<unsigned>(byte));
  return buf;
}

}  // namespace

std::optional<Utf8Error> first_utf8_error(std::string_view text) {
  const auto at = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  std::size_t i = 0;
  while (i < text.size()) {
    const unsigned char lead = at(i);
    if (lead == 0) return Utf8Error{i, "a NUL byte"};
    if (lead < 0x80) {
      ++i;
      continue;
    }
    // The sequence's length and the range its second byte must lie in (RFC 3629,
    // table 3-7 of the Unicode standard): this excludes overlong forms (C0, C1, E0 80..9F,
    // F0 80..8F), surrogates (ED A0..BF) and code points above U+10FFFF (F4 90..BF, F5..FF).
    std::size_t length = 0;
    unsigned char low = 0x80, high = 0xbf;
    if (lead >= 0xc2 && lead <= 0xdf) {
      length = 2;
    } else if (lead >= 0xe0 && lead <= 0xef) {
      length = 3;
      if (lead == 0xe0) low = 0xa0;
      if (lead == 0xed) high = 0x9f;
    } else if (lead >= 0xf0 && lead <= 0xf4) {
      length = 4;
      if (lead == 0xf0) low = 0x90;
      if (lead == 0xf4) high = 0x8f;
    } else {
      return Utf8Error{i, "byte " + hex(lead) + " cannot start a UTF-8 sequence"};
    }
    if (text.size() - i < length) {
      return Utf8Error{i, "the text ends inside the " + std::to_string(length) + "-byte sequence that byte " +
                              hex(lead) + " starts"};
    }
    for (std::size_t k = 1; k < length; ++k) {
      const unsigned char c = at(i + k);
      const unsigned char lo = k == 1 ? low : 0x80, hi = k == 1 ? high : 0xbf;
      if (c < lo || c > hi) {
        return Utf8Error{i, "byte " + hex(c) + " at offset " + std::to_string(i + k) + " cannot follow " +
                                hex(lead) + " in a UTF-8 sequence"};
      }
    }
    i += length;
  }
  return std::nullopt;
}

}  // namespace avf
