#include "avf/core/escape.hpp"

#include <algorithm>

namespace avf {

std::string escaped(std::string_view text, std::size_t max_chars) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(std::min(text.size(), max_chars) + 3);
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    const bool plain = c >= 0x20 && c < 0x7f && c != '\\';
    const std::size_t width = plain ? 1 : (c == '\\' ? 2 : 4);
    if (out.size() + width > max_chars) {
      out += "...";
      return out;
    }
    if (plain) {
      out += ch;
    } else if (c == '\\') {
      out += "\\\\";
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
    }
  }
  return out;
}

}  // namespace avf
