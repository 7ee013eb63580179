// libFuzzer target: avf-supervisor's launch files (deploy/supervisor/launch_file.hpp,
// parse_launch_text: JSON syntax, unknown keys, types, ranges, duplicate names,
// placeholders), the parser tests/deploy/test_launch_file.cpp tests.
//
// Input: the launch file's text. Seeds (corpus/launch_file/): configs/launch/*.json.
//
// Properties: either a spec without problems or problems without a spec, each problem a
// non-empty sentence; in a spec every process name is valid ([A-Za-z0-9._-]+, at most
// 64, not starting with '.') and unique, and no executable, argument or environment
// entry holds a NUL (execve would cut it short without a word).
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>
#include <string_view>

#include "fuzz_util.hpp"
#include "launch_file.hpp"

namespace {

bool no_nul(std::string_view s) { return s.find('\0') == std::string_view::npos; }

bool valid_name(std::string_view name) {
  if (name.empty() || name.size() > 64 || name.front() == '.') return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const avf::supervisor::LaunchContext context{"/etc/avf", "/opt/avf/bin", "/usr/bin:/bin"};
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto result = avf::supervisor::parse_launch_text(text, context);
  AVF_FUZZ_CHECK(result.spec.has_value() != !result.problems.empty(),
                 "a result with both a spec and problems, or neither");
  for (const auto& p : result.problems) {
    AVF_FUZZ_CHECK(!p.empty(), "an empty problem");
    avf::fuzz::check_message(p);
  }
  if (!result.spec) return 0;
  std::set<std::string> names;
  for (const auto& proc : result.spec->processes) {
    AVF_FUZZ_CHECK(valid_name(proc.name), "an invalid process name was accepted");
    AVF_FUZZ_CHECK(names.insert(proc.name).second, "a duplicate process name was accepted");
    AVF_FUZZ_CHECK(no_nul(proc.executable), "an executable holding a NUL was accepted");
    for (const auto& a : proc.args) AVF_FUZZ_CHECK(no_nul(a), "an argument holding a NUL was accepted");
    for (const auto& [k, v] : proc.env) {
      AVF_FUZZ_CHECK(no_nul(k) && no_nul(v), "an environment entry holding a NUL was accepted");
    }
  }
  for (const auto& [k, v] : result.spec->environment) {
    AVF_FUZZ_CHECK(no_nul(k) && no_nul(v), "an environment entry holding a NUL was accepted");
  }
  return 0;
}
