// Text from a file or another process that a third-party parser reads as UTF-8 is
// checked first: a parser that trusts a multi-byte lead byte can step over the end of
// the text (docs/reliability.md, finding 11), so a document that is not well-formed UTF-8
// is refused with the offset of the first bad byte, before the parser sees it.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace avf {

// Where `text` stops being well-formed UTF-8 text without NUL bytes (RFC 3629: no
// overlong forms, no surrogates, nothing above U+10FFFF, no sequence cut short by the
// end), with the reason; nullopt if all of it is.
struct Utf8Error {
  std::size_t offset;  // of the first byte of the bad or truncated sequence
  std::string reason;  // e.g. "byte 0xf5 cannot start a UTF-8 sequence"
};
std::optional<Utf8Error> first_utf8_error(std::string_view text);

}  // namespace avf
