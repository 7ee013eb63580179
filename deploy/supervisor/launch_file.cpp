#include "launch_file.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <system_error>

#include "avf/core/escape.hpp"

namespace avf::supervisor {

namespace {

using nlohmann::json;

// Upper bound for every duration in the file: an hour. Larger values are typos
// (seconds written as milliseconds twice over), not intentions.
constexpr std::int64_t kMaxDurationMs = 3'600'000;

const std::set<std::string_view> kTopLevelKeys{"processes", "restart_backoff_ms", "stop_timeout_ms",
                                               "environment", "fastdds_shm_clean"};
const std::set<std::string_view> kProcessKeys{"name", "executable", "args",
                                              "env",  "restart",    "start_delay_ms"};
const std::set<std::string_view> kBackoffKeys{"initial", "max", "reset_after_ms"};

std::string type_name(const json& value) {
  if (value.is_number_integer()) return "integer";
  if (value.is_number_float()) return "number";
  return value.type_name();
}

std::string json_quoted(std::string_view text) { return json(std::string(text)).dump(); }

// Collects problems, each prefixed with the key path it concerns.
class Problems {
 public:
  void add(const std::string& path, const std::string& message) {
    list_.push_back(path.empty() ? message : path + ": " + message);
  }
  [[nodiscard]] bool empty() const { return list_.empty(); }
  std::vector<std::string> take() { return std::move(list_); }

 private:
  std::vector<std::string> list_;
};

// JSON allows "\u0000" in a string; execve would silently cut an argument, the
// executable or a variable there, so such a value is refused (true: it was).
bool reject_nul(const std::string& value, const std::string& path, Problems& problems) {
  if (value.find('\0') == std::string::npos) return false;
  problems.add(path, "holds a NUL character (\\u0000), which would cut the value short when "
                     "the process starts");
  return true;
}

void check_known_keys(const json& object, const std::set<std::string_view>& known,
                      const std::string& path, Problems& problems) {
  for (const auto& [key, value] : object.items()) {
    if (known.count(key) == 0) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      // The key is the file's, any bytes: escaped (found by fuzz_launch_file, strict messages).
      const std::string shown = escaped(key, 64);
      problems.add(path.empty() ? shown : path + "." + shown, "unknown key (known keys: " + list + ")");
    }
  }
}

// Reads an optional non-negative integer number of milliseconds in [min_ms, kMaxDurationMs].
void read_duration(const json& object, const char* key, const std::string& path,
                   std::int64_t min_ms, std::chrono::milliseconds& out, Problems& problems) {
  const auto it = object.find(key);
  if (it == object.end()) return;
  const std::string key_path = path.empty() ? key : path + "." + key;
  if (!it->is_number_integer()) {
    problems.add(key_path, "expected an integer number of milliseconds, got " + type_name(*it));
    return;
  }
  const auto value = it->get<std::int64_t>();
  if (value < min_ms || value > kMaxDurationMs) {
    problems.add(key_path, "must be in [" + std::to_string(min_ms) + ", " +
                               std::to_string(kMaxDurationMs) + "] ms, got " +
                               std::to_string(value));
    return;
  }
  out = std::chrono::milliseconds(value);
}

bool is_placeholder_name(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(),
                                      [](char c) { return (c >= 'a' && c <= 'z') || c == '_'; });
}

// Replaces {config_dir} and {bin_dir}. Any other {lowercase_word} is reported: it is
// almost certainly a misspelt placeholder. Braces around anything else are left as
// they are (a JSON argument, a shell pattern).
std::string substitute(std::string_view text, const LaunchContext& context, const std::string& path,
                       Problems& problems) {
  std::string out;
  out.reserve(text.size());
  std::size_t pos = 0;
  while (pos < text.size()) {
    const auto open = text.find('{', pos);
    if (open == std::string_view::npos) break;
    const auto close = text.find('}', open + 1);
    if (close == std::string_view::npos) break;
    const auto name = text.substr(open + 1, close - open - 1);
    out.append(text.substr(pos, open - pos));
    if (name == "config_dir") {
      out += context.config_dir;
    } else if (name == "bin_dir") {
      out += context.bin_dir;
    } else {
      if (is_placeholder_name(name)) {
        problems.add(path, "unknown placeholder {" + std::string(name) +
                               "} (known: {config_dir}, {bin_dir})");
      }
      out.append(text.substr(open, close - open + 1));
    }
    pos = close + 1;
  }
  out.append(text.substr(std::min(pos, text.size())));
  return out;
}

bool is_valid_process_name(std::string_view name) {
  return !name.empty() && name.size() <= 64 && name.front() != '.' &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '.' || c == '_' || c == '-';
         });
}

bool is_valid_env_name(std::string_view name) {
  return !name.empty() && name.find('=') == std::string_view::npos &&
         name.find('\0') == std::string_view::npos;
}

void read_environment(const json& object, const char* key, const std::string& path,
                      const LaunchContext& context, std::map<std::string, std::string>& out,
                      Problems& problems) {
  const auto it = object.find(key);
  if (it == object.end()) return;
  const std::string key_path = path.empty() ? key : path + "." + key;
  if (!it->is_object()) {
    problems.add(key_path, "expected an object of string values, got " + type_name(*it));
    return;
  }
  for (const auto& [name, value] : it->items()) {
    const std::string entry_path = key_path + "." + name;
    if (!is_valid_env_name(name)) {
      problems.add(entry_path, "not a valid environment variable name");
      continue;
    }
    if (!value.is_string()) {
      problems.add(entry_path, "expected a string, got " + type_name(value) +
                                   " (write numbers as strings: \"42\")");
      continue;
    }
    if (reject_nul(value.get<std::string>(), entry_path, problems)) continue;
    out[name] = substitute(value.get<std::string>(), context, entry_path, problems);
  }
}

ProcessSpec read_process(const json& entry, const std::string& path, const LaunchContext& context,
                         Problems& problems) {
  ProcessSpec process;
  check_known_keys(entry, kProcessKeys, path, problems);

  if (const auto it = entry.find("name"); it == entry.end()) {
    problems.add(path + ".name", "missing (every process needs a unique name)");
  } else if (!it->is_string()) {
    problems.add(path + ".name", "expected a string, got " + type_name(*it));
  } else if (!is_valid_process_name(it->get<std::string>())) {
    problems.add(path + ".name", json_quoted(it->get<std::string>()) +
                                     " is not a valid name (1-64 characters of A-Z a-z 0-9 . _ -,"
                                     " not starting with '.')");
  } else {
    process.name = it->get<std::string>();
  }

  if (const auto it = entry.find("executable"); it == entry.end()) {
    problems.add(path + ".executable", "missing");
  } else if (!it->is_string()) {
    problems.add(path + ".executable", "expected a string, got " + type_name(*it));
  } else if (it->get<std::string>().empty()) {
    problems.add(path + ".executable", "must not be empty");
  } else if (!reject_nul(it->get<std::string>(), path + ".executable", problems)) {
    process.executable =
        substitute(it->get<std::string>(), context, path + ".executable", problems);
  }

  if (const auto it = entry.find("args"); it != entry.end()) {
    if (!it->is_array()) {
      problems.add(path + ".args", "expected an array of strings, got " + type_name(*it));
    } else {
      for (std::size_t i = 0; i < it->size(); ++i) {
        const auto& arg = (*it)[i];
        const std::string arg_path = path + ".args[" + std::to_string(i) + "]";
        if (!arg.is_string()) {
          problems.add(arg_path, "expected a string, got " + type_name(arg));
          continue;
        }
        if (reject_nul(arg.get<std::string>(), arg_path, problems)) continue;
        process.args.push_back(substitute(arg.get<std::string>(), context, arg_path, problems));
      }
    }
  }

  read_environment(entry, "env", path, context, process.env, problems);

  if (const auto it = entry.find("restart"); it != entry.end()) {
    const std::string restart = it->is_string() ? it->get<std::string>() : std::string();
    if (restart == "on-failure") {
      process.restart = RestartPolicy::kOnFailure;
    } else if (restart == "always") {
      process.restart = RestartPolicy::kAlways;
    } else if (restart == "never") {
      process.restart = RestartPolicy::kNever;
    } else {
      problems.add(path + ".restart",
                   "expected one of \"on-failure\", \"always\", \"never\", got " +
                       (it->is_string() ? json_quoted(restart) : type_name(*it)));
    }
  }

  read_duration(entry, "start_delay_ms", path, 0, process.start_delay, problems);
  return process;
}

// Parses everything it can; the spec is returned even when there are problems so
// that load_launch_file() can also report missing executables in the same run.
std::pair<LaunchSpec, std::vector<std::string>> parse_all(std::string_view text,
                                                          const LaunchContext& context) {
  Problems problems;
  LaunchSpec spec;
  json root;
  try {
    root = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/true,
                       /*ignore_comments=*/false);
  } catch (const json::exception& error) {
    // parse_error, or out_of_range for a number beyond a double (1e400). nlohmann's
    // message carries line and column or the number; drop its "[json.exception...]" tag.
    std::string message = error.what();
    if (const auto tag_end = message.find("] ");
        message.rfind("[json.exception", 0) == 0 && tag_end != std::string::npos) {
      message = message.substr(tag_end + 2);
    }
    // It quotes the last bytes read as they are, which may be binary: escaped.
    problems.add("", "malformed JSON: " + escaped(message, 240));
    return {std::move(spec), problems.take()};
  }

  if (!root.is_object()) {
    problems.add("", "the launch file must hold a JSON object, got " + type_name(root));
    return {std::move(spec), problems.take()};
  }

  check_known_keys(root, kTopLevelKeys, "", problems);

  const auto processes = root.find("processes");
  if (processes == root.end()) {
    problems.add("processes", "missing (an array of process entries)");
  } else if (!processes->is_array()) {
    problems.add("processes", "expected an array, got " + type_name(*processes));
  } else if (processes->empty()) {
    problems.add("processes", "is empty: nothing to supervise");
  } else {
    std::map<std::string, std::size_t> first_index_of_name;
    for (std::size_t i = 0; i < processes->size(); ++i) {
      const std::string path = "processes[" + std::to_string(i) + "]";
      const auto& entry = (*processes)[i];
      if (!entry.is_object()) {
        problems.add(path, "expected an object, got " + type_name(entry));
        continue;
      }
      ProcessSpec process = read_process(entry, path, context, problems);
      if (!process.name.empty()) {
        const auto [it, inserted] = first_index_of_name.emplace(process.name, i);
        if (!inserted) {
          problems.add(path + ".name", "duplicate name " + json_quoted(process.name) +
                                           " (also used by processes[" +
                                           std::to_string(it->second) + "])");
        }
      }
      spec.processes.push_back(std::move(process));
    }
  }

  if (const auto backoff = root.find("restart_backoff_ms"); backoff != root.end()) {
    if (!backoff->is_object()) {
      problems.add("restart_backoff_ms", "expected an object, got " + type_name(*backoff));
    } else {
      check_known_keys(*backoff, kBackoffKeys, "restart_backoff_ms", problems);
      read_duration(*backoff, "initial", "restart_backoff_ms", 1, spec.restart_backoff.initial,
                    problems);
      read_duration(*backoff, "max", "restart_backoff_ms", 1, spec.restart_backoff.max, problems);
      read_duration(*backoff, "reset_after_ms", "restart_backoff_ms", 1,
                    spec.restart_backoff.reset_after, problems);
    }
  }
  if (spec.restart_backoff.initial > spec.restart_backoff.max) {
    problems.add("restart_backoff_ms",
                 "initial (" + std::to_string(spec.restart_backoff.initial.count()) +
                     " ms) must not exceed max (" +
                     std::to_string(spec.restart_backoff.max.count()) + " ms)");
  }

  read_duration(root, "stop_timeout_ms", "", 0, spec.stop_timeout, problems);
  read_environment(root, "environment", "", context, spec.environment, problems);

  if (const auto it = root.find("fastdds_shm_clean"); it != root.end()) {
    if (!it->is_boolean()) {
      problems.add("fastdds_shm_clean", "expected true or false, got " + type_name(*it));
    } else {
      spec.fastdds_shm_clean = it->get<bool>();
    }
  }

  return {std::move(spec), problems.take()};
}

}  // namespace

std::string_view to_string(RestartPolicy policy) {
  switch (policy) {
    case RestartPolicy::kOnFailure:
      return "on-failure";
    case RestartPolicy::kAlways:
      return "always";
    case RestartPolicy::kNever:
      return "never";
  }
  return "?";
}

LaunchResult parse_launch_text(std::string_view text, const LaunchContext& context) {
  auto [spec, problems] = parse_all(text, context);
  if (!problems.empty()) return {std::nullopt, std::move(problems)};
  return {std::move(spec), {}};
}

std::optional<std::filesystem::path> find_executable(std::string_view name,
                                                     std::string_view bin_dir,
                                                     std::string_view path_env) {
  namespace fs = std::filesystem;
  const auto usable = [](const fs::path& candidate) {
    std::error_code error;
    return fs::is_regular_file(candidate, error) && ::access(candidate.c_str(), X_OK) == 0;
  };
  if (name.empty()) return std::nullopt;
  if (name.find('/') != std::string_view::npos) {
    const fs::path candidate = fs::absolute(fs::path(name));
    return usable(candidate) ? std::optional(candidate) : std::nullopt;
  }
  if (!bin_dir.empty()) {
    const fs::path candidate = fs::absolute(fs::path(bin_dir) / name);
    if (usable(candidate)) return candidate;
  }
  std::size_t begin = 0;
  while (begin <= path_env.size()) {
    auto end = path_env.find(':', begin);
    if (end == std::string_view::npos) end = path_env.size();
    const auto dir = path_env.substr(begin, end - begin);
    // An empty PATH entry means the working directory (POSIX).
    const fs::path candidate = fs::absolute(fs::path(dir.empty() ? "." : dir) / name);
    if (usable(candidate)) return candidate;
    begin = end + 1;
  }
  return std::nullopt;
}

std::vector<std::string> resolve_executables(LaunchSpec& spec, const LaunchContext& context) {
  std::vector<std::string> problems;
  for (std::size_t i = 0; i < spec.processes.size(); ++i) {
    auto& process = spec.processes[i];
    if (process.executable.empty()) continue;  // already reported by the parser
    const auto found = find_executable(process.executable, context.bin_dir, context.path_env);
    if (found) {
      process.resolved_executable = *found;
      continue;
    }
    std::string where;
    if (process.executable.find('/') != std::string::npos) {
      where = "no executable file at that path";
    } else {
      where = "not found as an executable file in --bin-dir (" +
              (context.bin_dir.empty() ? std::string("none") : context.bin_dir) + ") nor in PATH";
    }
    problems.push_back("processes[" + std::to_string(i) +
                       "].executable: " + json_quoted(process.executable) + " (process " +
                       json_quoted(process.name) + "): " + where);
  }
  return problems;
}

LaunchResult load_launch_file(const std::filesystem::path& file, const LaunchContext& context) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    return {std::nullopt,
            {file.string() + ": cannot open: " + std::generic_category().message(errno)}};
  }
  std::ostringstream text;
  text << in.rdbuf();
  auto [spec, problems] = parse_all(text.str(), context);
  for (auto& problem : resolve_executables(spec, context)) problems.push_back(std::move(problem));
  for (auto& problem : problems) problem = file.string() + ": " + problem;
  if (!problems.empty()) return {std::nullopt, std::move(problems)};
  return {std::move(spec), {}};
}

}  // namespace avf::supervisor
