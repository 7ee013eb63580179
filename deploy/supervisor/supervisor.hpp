// avf-supervisor's event loop: starts the processes of a launch file, restarts them
// after a backoff when they exit, and stops them all on SIGTERM, SIGINT or SIGHUP.
// Behaviour in full: docs/supervision.md.
#pragma once

#include <sys/resource.h>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "launch_file.hpp"
#include "line_prefixer.hpp"
#include "restart_backoff.hpp"
#include "status_file.hpp"

namespace avf::supervisor {

struct SupervisorOptions {
  std::filesystem::path log_dir;       // empty: children's output to stderr, prefixed
  std::filesystem::path status_file;   // empty: no status file
  std::filesystem::path fastdds_tool;  // empty: no `fastdds shm clean` before restarts
};

class Supervisor {
 public:
  // Precondition: `spec` came from load_launch_file() (validated, executables resolved).
  Supervisor(LaunchSpec spec, SupervisorOptions options);
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  // Runs until a stop signal has been handled and every child is reaped (returns 0),
  // or until every process has ended for good under its restart policy (returns 0 if
  // all exited with code 0, else 1). Returns 1 on a setup failure (signalfd, ...).
  // Call once, from a single-threaded process.
  int run();

 private:
  using Clock = std::chrono::steady_clock;

  struct Child {
    ProcessSpec spec;
    std::vector<std::string> argv;
    std::vector<std::string> envp;
    RestartBackoff backoff;
    ProcessStatus status;
    Clock::time_point started_at{};
    std::optional<Clock::time_point> start_at;  // when pending or in backoff
    std::uint64_t clean_ticket = 0;             // the cleaner run that must finish before the start
  };

  // One output pipe of one child instance; lives until the pipe reaches end of file.
  struct Relay {
    int fd;
    LinePrefixer prefixer;
  };

  // Runs `fastdds shm clean`, one run at a time. A restart waits for a run that began
  // after the process died, so the dead process's shared-memory files are gone first.
  struct ShmCleaner {
    std::filesystem::path tool;
    pid_t pid = 0;
    std::uint64_t started = 0;   // runs begun
    std::uint64_t finished = 0;  // runs ended (ok or not)
    bool rerun = false;          // a death happened while a run was under way
    Clock::time_point deadline{};
  };

  bool setup_signals();
  void handle_signals();
  void begin_stop(int signal);
  void kill_remaining();
  void reap_children();
  // `cpu`: the run's CPU time from wait4(2) (none for a start that failed).
  void on_child_exit(Child& child, const std::string& how, bool clean, const rusage* cpu = nullptr);
  void start_child(Child& child);
  void start_due_children(Clock::time_point now);
  std::uint64_t request_shm_clean();
  void start_cleaner_run();
  void on_cleaner_exit(int status);
  void reap_adopted_orphans();
  void drain_relay(Relay& relay, bool until_eof);
  void drain_all_relays();
  int poll_timeout_ms(Clock::time_point now) const;
  [[nodiscard]] bool anything_alive() const;
  [[nodiscard]] bool all_ended() const;
  void write_status();
  void write_stderr(const std::string& text) const;

  LaunchSpec spec_;
  SupervisorOptions options_;
  std::vector<Child> children_;
  std::vector<std::unique_ptr<Relay>> relays_;
  ShmCleaner cleaner_;
  int signal_fd_ = -1;
  bool stopping_ = false;
  bool kill_sent_ = false;
  Clock::time_point stop_deadline_{};
  bool status_dirty_ = true;
  bool status_write_failed_ = false;
};

// "exit code 3", "signal 9 (SIGKILL)", "signal 6 (SIGABRT, core dumped)" for a
// waitpid() status.
std::string describe_wait_status(int status);

}  // namespace avf::supervisor
