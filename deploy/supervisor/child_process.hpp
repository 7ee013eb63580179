// Starting one supervised child: fork + exec with the settings that keep it under the
// supervisor's control (own process group, parent-death signal, clean signal state).
#pragma once

#include <sys/types.h>

#include <csignal>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace avf::supervisor {

struct SpawnRequest {
  std::filesystem::path executable;   // absolute path
  std::vector<std::string> argv;      // argv[0] first
  std::vector<std::string> envp;      // "NAME=value" entries, the complete environment
  int output_fd = -1;                 // becomes the child's stdout and stderr; -1: /dev/null
  int parent_death_signal = SIGTERM;  // sent to the child when the supervisor dies
};

struct SpawnResult {
  pid_t pid = -1;     // > 0 on success
  std::string error;  // why fork or exec failed, when pid == -1
};

// Starts the child. The child
//  - leads a new process group (pgid == pid), so the supervisor can signal it together
//    with anything it forks, and a Ctrl-C in the supervisor's terminal reaches only the
//    supervisor, which then stops the children itself (one SIGTERM each, never a
//    Ctrl-C death mistaken for a crash);
//  - has PR_SET_PDEATHSIG set, so it is signalled if the supervisor is killed outright;
//  - starts with an empty signal mask and every disposition at default (a blocked or
//    ignored signal would otherwise be inherited across exec);
//  - reads /dev/null as stdin.
// Returns only after exec succeeded or failed: an exec failure (reported through a
// close-on-exec pipe) is returned as an error and the child is already reaped.
// Precondition: the calling process is single-threaded (PR_SET_PDEATHSIG follows the
// thread that forked, and only async-signal-safe calls are made between fork and exec).
SpawnResult spawn_child(const SpawnRequest& request);

// The environment of a child: `inherited` ("NAME=value" entries, the supervisor's own
// environment), then `common`, then `specific`, each overriding the one before.
// NOTIFY_SOCKET, WATCHDOG_PID, WATCHDOG_USEC and LISTEN_* are dropped from `inherited`:
// they describe the supervisor's own systemd service, not the children's.
std::vector<std::string> merge_environment(const std::vector<std::string>& inherited,
                                           const std::map<std::string, std::string>& common,
                                           const std::map<std::string, std::string>& specific);

// The current process's environment as "NAME=value" entries.
std::vector<std::string> current_environment();

}  // namespace avf::supervisor
