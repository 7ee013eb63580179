// The supervisor's status file: one JSON document describing every process, replaced
// atomically (write a temporary file beside it, then rename) so a reader never sees a
// half-written file. Format: docs/supervision.md.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace avf::supervisor {

enum class ProcessState {
  kPending,  // not started yet (waiting for its start_delay_ms)
  kRunning,
  kBackoff,  // exited, waiting for its restart
  kStopped,  // exited with code 0 and not restarted, or stopped by the supervisor
  kFailed,   // exited otherwise and not restarted
};

std::string_view to_string(ProcessState state);

struct ProcessStatus {
  std::string name;
  pid_t pid = 0;  // 0 when not running
  ProcessState state = ProcessState::kPending;
  std::uint64_t restarts = 0;
  std::string last_exit;        // "" before the first exit, else e.g. "exit code 1"
  std::int64_t backoff_ms = 0;  // the delay of the pending restart (state backoff), else 0
  // CPU time of the last run that ended, as wait4(2) reports it [s] (0 before the first exit).
  double last_cpu_user_s = 0;
  double last_cpu_system_s = 0;
};

// The status document. `supervisor_state` is "running", "stopping" or "exited".
std::string render_status(pid_t supervisor_pid, std::string_view supervisor_state,
                          const std::vector<ProcessStatus>& processes);

// Writes `content` to `path` through `path`.tmp and rename(2). Returns "" on success,
// else a description of the failure (the old file, if any, is left in place).
std::string write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace avf::supervisor
