#include "line_prefixer.hpp"

#include <utility>

namespace avf::supervisor {

LinePrefixer::LinePrefixer(std::string prefix, std::size_t max_line)
    : prefix_(std::move(prefix)), max_line_(max_line == 0 ? 1 : max_line) {}

void LinePrefixer::emit(std::string_view line, std::string& out) const {
  out += prefix_;
  out += line;
  out += '\n';
}

void LinePrefixer::feed(std::string_view bytes, std::string& out) {
  while (!bytes.empty()) {
    const auto newline = bytes.find('\n');
    const auto take = newline == std::string_view::npos ? bytes.size() : newline;
    const auto room = max_line_ - partial_.size();
    if (take >= room) {
      // The line reaches the length limit: emit max_line_ bytes and go on with the rest.
      partial_.append(bytes.substr(0, room));
      emit(partial_, out);
      partial_.clear();
      bytes.remove_prefix(room);
      // A newline right at the cut ends the line that was just emitted.
      if (take == room && newline != std::string_view::npos) bytes.remove_prefix(1);
      continue;
    }
    if (newline == std::string_view::npos) {
      partial_.append(bytes);
      return;
    }
    partial_.append(bytes.substr(0, newline));
    emit(partial_, out);
    partial_.clear();
    bytes.remove_prefix(newline + 1);
  }
}

void LinePrefixer::finish(std::string& out) {
  if (partial_.empty()) return;
  emit(partial_, out);
  partial_.clear();
}

}  // namespace avf::supervisor
