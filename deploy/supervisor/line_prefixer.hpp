// Turns a child's byte stream into whole lines prefixed with the child's name, so the
// output of several processes sharing the supervisor's stderr stays readable.
// Pure: bytes in, text out; the caller does the reading and writing.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace avf::supervisor {

class LinePrefixer {
 public:
  // Lines longer than `max_line` bytes are cut there (each piece gets the prefix), so a
  // child writing without newlines cannot make the supervisor buffer without bound.
  explicit LinePrefixer(std::string prefix, std::size_t max_line = 16 * 1024);

  // Appends every line completed by `bytes` to `out`, as prefix + line + '\n'.
  void feed(std::string_view bytes, std::string& out);

  // End of stream: appends the unterminated rest, if any, with a newline.
  void finish(std::string& out);

 private:
  void emit(std::string_view line, std::string& out) const;

  std::string prefix_;
  std::size_t max_line_;
  std::string partial_;
};

}  // namespace avf::supervisor
