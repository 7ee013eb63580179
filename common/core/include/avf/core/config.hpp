// Configuration: every parameter declared once (type, default, unit, bounds,
// description), read from JSON, validated with every problem reported by key path.
//
// A parameter struct declares itself in one function, used both to read a file and to
// print the documentation table:
//
//   struct LoopParams {
//     double period_s = 0.001;
//     void declare(config::Section& s) {
//       s.number("period_s", period_s, {.min = 1e-5, .max = 1.0}, "s", "control period");
//     }
//   };
//
// Errors: the Binder collects issues instead of throwing; load_config() throws
// ConfigError with all of them at once.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace avf::config {

struct Issue {
  std::string key;     // dotted key path, e.g. "fixture.k_n"
  std::string reason;  // what is wrong, with the offending value
};

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string source, std::vector<Issue> issues);
  const std::vector<Issue>& issues() const { return issues_; }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::vector<Issue> issues_;
};

struct Bounds {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;  // true: value must be > min
};

// One documented parameter (for --print-config-schema and docs/configuration.md).
struct ParamDoc {
  std::string key;
  std::string type;
  std::string default_value;
  std::string unit;
  std::string range;
  std::string description;
};

// Shared state of one binding pass over a JSON document.
struct BindState {
  std::vector<Issue> issues;
  std::vector<ParamDoc> docs;
  std::filesystem::path base_dir;  // directory of the file, for relative paths
};

// A JSON object being bound to a parameter struct. Missing keys take their default;
// present keys are type- and range-checked; keys nobody declared are reported by
// finish() (a misspelt key is an error, not a silent default).
class Section {
 public:
  Section(const nlohmann::json* node, std::string path, BindState& state);

  void number(std::string_view key, double& value, Bounds bounds, std::string_view unit,
              std::string_view description);
  void integer(std::string_view key, std::int64_t& value, Bounds bounds,
               std::string_view unit, std::string_view description);
  template <class Int>
    requires std::is_integral_v<Int> && (!std::is_same_v<Int, bool>) &&
             (!std::is_same_v<Int, std::int64_t>)
  void integer(std::string_view key, Int& value, Bounds bounds, std::string_view unit,
               std::string_view description) {
    std::int64_t v = static_cast<std::int64_t>(value);
    integer(key, v, bounds, unit, description);
    value = static_cast<Int>(v);
  }
  void boolean(std::string_view key, bool& value, std::string_view description);
  // A string; if `choices` is not empty the value must be one of them.
  void string(std::string_view key, std::string& value, std::string_view description,
              std::vector<std::string> choices = {});
  // A file or directory path; relative paths are resolved against the file's directory.
  void path(std::string_view key, std::filesystem::path& value, std::string_view description);
  // Fixed-size array of numbers.
  void numbers(std::string_view key, double* values, std::size_t count, Bounds bounds,
               std::string_view unit, std::string_view description);

  // A nested object. The callback declares its members.
  void section(std::string_view key, std::string_view description,
               const std::function<void(Section&)>& declare);

  // A cross-field rule: records `reason` under `key` when `ok` is false.
  void require(bool ok, std::string_view key, std::string reason);

  // Reports keys present in the JSON object that were never declared.
  void finish();

  const std::string& path_prefix() const { return path_; }
  // For a value the members above do not read (an array of objects): the JSON under `key`
  // (declared; nullptr when absent) and this binding's state, to bind elements with
  // Sections of their own and record their docs and issues.
  const nlohmann::json* raw(std::string_view key) { return find(key); }
  BindState& state() { return state_; }

 private:
  const nlohmann::json* find(std::string_view key);
  std::string full(std::string_view key) const;
  void document(std::string_view key, std::string type, std::string def, std::string unit,
                std::string range, std::string_view description);

  const nlohmann::json* node_;
  std::string path_;
  BindState& state_;
  std::vector<std::string> declared_;
};

std::string describe_bounds(const Bounds& b);

// Reads and parses a JSON file; throws ConfigError for a missing file or malformed JSON
// (with the line and column).
nlohmann::json read_json_file(const std::filesystem::path& file);

// Binds `root` with `declare` and throws ConfigError if anything is wrong.
void bind_or_throw(const nlohmann::json& root, const std::filesystem::path& base_dir,
                   const std::string& source,
                   const std::function<void(Section&)>& declare);

// The documentation of every parameter `declare` declares, bound against an empty
// document (so every value shown is the default).
std::vector<ParamDoc> document(const std::function<void(Section&)>& declare);

// Markdown table of `docs`.
std::string docs_to_markdown(const std::vector<ParamDoc>& docs);

}  // namespace avf::config
