// A number in a message as a person writes it: 2, 0.5, 1.25, 1e+09, inf (the stream's
// default: six significant digits, no trailing zeros). One form for every refusal and
// error text, so the same value reads the same in each. Allocates; not for the
// real-time path.
#pragma once

#include <sstream>
#include <string>

namespace avf {

inline std::string format_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace avf
