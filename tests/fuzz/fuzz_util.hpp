// Helpers shared by the libFuzzer targets of tests/fuzz/.
//
// Most loaders under test read files (as the services do), so an input is written to a
// scratch file first: one directory per fuzzing process, in /dev/shm when it exists (no
// disk traffic at thousands of inputs a second), removed at exit.
//
// What counts as a finding: a sanitizer report, a timeout, a leak, an exception of a type
// the unit's header does not promise (it escapes LLVMFuzzerTestOneInput and aborts), or
// a property the target checks (AVF_FUZZ_CHECK). With AVF_FUZZ_STRICT_MESSAGES=1 an
// error message holding a byte that is not printable ASCII is one too (the rule of
// issue 15: never echo raw bytes of bad input); off by default, so the other findings
// are not hidden behind it.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

namespace avf::fuzz {

// Aborts (a crash libFuzzer saves) with `what` when `ok` is false.
#define AVF_FUZZ_CHECK(ok, what)                                                     \
  do {                                                                               \
    if (!(ok)) {                                                                     \
      std::fprintf(stderr, "fuzz property violated at %s:%d: %s\n", __FILE__, __LINE__, \
                   std::string(what).c_str());                                      \
      std::abort();                                                                  \
    }                                                                                \
  } while (false)

inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path base;
    if (const char* env = std::getenv("AVF_FUZZ_SCRATCH"); env != nullptr && *env != '\0') {
      base = env;
    } else if (std::filesystem::is_directory("/dev/shm")) {
      base = "/dev/shm";
    } else {
      base = std::filesystem::temp_directory_path();
    }
    auto d = base / ("avf-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  // Registered after `dir` is constructed, so it runs before `dir` is destroyed.
  static const bool cleanup = [] {
    return std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    }) == 0;
  }();
  (void)cleanup;
  return dir;
}

// Writes `bytes` to `file` (replacing it).
inline void write_file(const std::filesystem::path& file, std::span<const std::uint8_t> bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// The file `name` in the scratch directory, holding `bytes`.
inline std::filesystem::path scratch_file(std::string_view name, std::span<const std::uint8_t> bytes) {
  const auto file = scratch_dir() / std::string(name);
  write_file(file, bytes);
  return file;
}

inline bool strict_messages() {
  static const bool strict = [] {
    const char* env = std::getenv("AVF_FUZZ_STRICT_MESSAGES");
    return env != nullptr && std::string_view(env) == "1";
  }();
  return strict;
}

// A message meant for a person: with AVF_FUZZ_STRICT_MESSAGES=1, any byte outside
// printable ASCII (newline and tab allowed) is a finding, reported escaped.
inline void check_message(std::string_view message) {
  if (!strict_messages()) return;
  for (std::size_t i = 0; i < message.size(); ++i) {
    const auto c = static_cast<unsigned char>(message[i]);
    if (c == '\n' || c == '\t' || (c >= 0x20 && c < 0x7f)) continue;
    std::string shown;
    for (unsigned char m : message) {
      if (m >= 0x20 && m < 0x7f) {
        shown += static_cast<char>(m);
      } else {
        char esc[8];
        std::snprintf(esc, sizeof esc, "\\x%02x", m);
        shown += esc;
      }
    }
    std::fprintf(stderr, "message holds byte 0x%02x at %zu: %s\n", c, i, shown.c_str());
    std::abort();
  }
}

// Splits `data` at the first occurrence of `sep`: (before, after); after is empty if none.
inline std::pair<std::span<const std::uint8_t>, std::span<const std::uint8_t>> split_at(
    std::span<const std::uint8_t> data, std::string_view sep) {
  const std::string_view text(reinterpret_cast<const char*>(data.data()), data.size());
  const auto at = text.find(sep);
  if (at == std::string_view::npos) return {data, {}};
  return {data.subspan(0, at), data.subspan(at + sep.size())};
}

}  // namespace avf::fuzz
