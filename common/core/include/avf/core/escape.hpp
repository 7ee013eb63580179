// Input quoted in a message (a CSV cell, a JSON string, a configuration value, a path
// name, bytes from a serial port) is printed escaped: a message must never carry raw
// control bytes or binary to a terminal or a log, and never an unbounded amount of it.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace avf {

// Printable ASCII (0x20..0x7e) as it is except the backslash, which doubles ("\\");
// every other byte (control characters, DEL, bytes >= 0x80 including UTF-8) as \xNN in
// lower-case hex. If the escaped text would be longer than `max_chars`, it is cut at a
// character boundary (never inside an escape) and "..." is appended, so the result has
// at most max_chars + 3 characters. Allocates; not for the real-time path.
std::string escaped(std::string_view text, std::size_t max_chars = 80);

}  // namespace avf
