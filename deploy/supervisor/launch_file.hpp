// The launch file of avf-supervisor: which processes to run, how to restart them and
// how long to wait for them to stop. Format and every key: docs/supervision.md.
//
// Parsing is split from resolution so the format can be tested without a filesystem:
// parse_launch_text() only reads the JSON text; resolve_executables() looks the
// executables up on disk. load_launch_file() does both.
#pragma once

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace avf::supervisor {

enum class RestartPolicy {
  kOnFailure,  // restart unless the process exited with code 0
  kAlways,     // restart whatever the exit
  kNever,      // leave it stopped (exit 0) or failed (anything else)
};

std::string_view to_string(RestartPolicy policy);

// Restart delays: the first restart waits `initial`, each further one twice the
// previous, at most `max`; a run that lasted `reset_after` starts the sequence over.
struct BackoffSettings {
  std::chrono::milliseconds initial{200};
  std::chrono::milliseconds max{5000};
  std::chrono::milliseconds reset_after{10000};
};

struct ProcessSpec {
  std::string name;                           // unique, [A-Za-z0-9._-]+ (a log file name)
  std::string executable;                     // as written, placeholders substituted
  std::filesystem::path resolved_executable;  // absolute path, set by resolve_executables()
  std::vector<std::string> args;              // placeholders substituted
  std::map<std::string, std::string> env;     // added to the environment of this process only
  RestartPolicy restart = RestartPolicy::kOnFailure;
  std::chrono::milliseconds start_delay{0};  // wait after the previous process started
};

struct LaunchSpec {
  std::vector<ProcessSpec> processes;
  BackoffSettings restart_backoff;
  std::chrono::milliseconds stop_timeout{3000};    // SIGTERM → SIGKILL grace period
  std::map<std::string, std::string> environment;  // added to every process
  bool fastdds_shm_clean = true;                   // run `fastdds shm clean` before each restart
};

// Values of the placeholders and the search path for executables.
struct LaunchContext {
  std::string config_dir;  // value of {config_dir}
  std::string bin_dir;     // value of {bin_dir}; searched first for bare executable names
  std::string path_env;    // PATH, searched after bin_dir
};

// Either a spec or every problem found, each naming its key path
// (e.g. `processes[2].restart: expected one of "on-failure", "always", "never"`).
struct LaunchResult {
  std::optional<LaunchSpec> spec;
  std::vector<std::string> problems;
};

// Parses and validates launch-file text: JSON syntax, unknown keys, types, ranges,
// duplicate names, placeholders. Does not touch the filesystem.
LaunchResult parse_launch_text(std::string_view text, const LaunchContext& context);

// Fills ProcessSpec::resolved_executable for every process. Returns the problems
// (missing or non-executable file), empty on success.
std::vector<std::string> resolve_executables(LaunchSpec& spec, const LaunchContext& context);

// Reads the file, parses it and resolves the executables. Problems are prefixed with
// the file name.
LaunchResult load_launch_file(const std::filesystem::path& file, const LaunchContext& context);

// The first executable regular file named `name` in `bin_dir`, then in the
// colon-separated `path_env`. A name containing '/' is taken as a path as it is
// (relative to the working directory). std::nullopt if none is found.
std::optional<std::filesystem::path> find_executable(std::string_view name,
                                                     std::string_view bin_dir,
                                                     std::string_view path_env);

}  // namespace avf::supervisor
