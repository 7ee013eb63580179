#include "supervisor.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

#include "child_process.hpp"

namespace avf::supervisor {

namespace {

// A `fastdds shm clean` that takes longer than this is killed and the restart goes on:
// cleaning is an improvement, never a reason to keep a service down.
constexpr std::chrono::seconds kCleanerTimeout{5};

constexpr std::size_t kReadChunk = 64 * 1024;

// At exit: how long adopted orphans (killed with their process group, or left over by a
// child that daemonised) get to die on their own, and then after SIGKILL.
constexpr std::chrono::milliseconds kOrphanGrace{250};
constexpr std::chrono::milliseconds kOrphanKillWait{1000};

// Processes whose parent is this one, from /proc (the adopted orphans, at exit).
std::vector<pid_t> own_children() {
  std::vector<pid_t> out;
  const pid_t self = ::getpid();
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", error)) {
    const auto name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string text;
    std::getline(stat, text);
    // "pid (comm) state ppid ...": comm may hold spaces and parentheses, so parse from
    // the last ')'.
    const auto close = text.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(text.substr(close + 1));
    std::string state;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid == self) out.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return out;
}

std::string signal_name(int signal) {
  const char* abbreviation = ::sigabbrev_np(signal);
  return abbreviation != nullptr ? std::string("SIG") + abbreviation : "?";
}

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

std::string wall_clock_now() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  ::localtime_r(&now, &local);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S", &local);
  return text;
}

}  // namespace

std::string describe_wait_status(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int signal = WTERMSIG(status);
    return "signal " + std::to_string(signal) + " (" + signal_name(signal) +
           (WCOREDUMP(status) ? ", core dumped)" : ")");
  }
  return "wait status " + std::to_string(status);
}

Supervisor::Supervisor(LaunchSpec spec, SupervisorOptions options)
    : spec_(std::move(spec)), options_(std::move(options)) {
  const auto inherited = current_environment();
  children_.reserve(spec_.processes.size());
  for (const auto& process : spec_.processes) {
    Child child{process, {}, {}, RestartBackoff(spec_.restart_backoff), {}, {}, {}, 0};
    child.argv.push_back(process.resolved_executable.string());
    child.argv.insert(child.argv.end(), process.args.begin(), process.args.end());
    child.envp = merge_environment(inherited, spec_.environment, process.env);
    child.status.name = process.name;
    children_.push_back(std::move(child));
  }
  cleaner_.tool = spec_.fastdds_shm_clean ? options_.fastdds_tool : std::filesystem::path();
}

Supervisor::~Supervisor() {
  for (auto& relay : relays_) ::close(relay->fd);
  if (signal_fd_ >= 0) ::close(signal_fd_);
}

bool Supervisor::setup_signals() {
  sigset_t mask;
  sigemptyset(&mask);
  for (const int signal : {SIGCHLD, SIGTERM, SIGINT, SIGHUP}) {
    sigaddset(&mask, signal);
    // An ignored signal is discarded before it reaches the signalfd, and dispositions are
    // inherited: a shell starts background jobs with SIGINT ignored, and a SIGCHLD left
    // ignored would have the kernel reap the children behind our back.
    std::signal(signal, SIG_DFL);
  }
  if (::sigprocmask(SIG_BLOCK, &mask, nullptr) != 0) {
    spdlog::critical("sigprocmask: {}", std::strerror(errno));
    return false;
  }
  signal_fd_ = ::signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
  if (signal_fd_ < 0) {
    spdlog::critical("signalfd: {}", std::strerror(errno));
    return false;
  }
  // A reader of our stderr going away must not kill the supervisor (and its children
  // with it); writes then fail with EPIPE, which is ignored.
  std::signal(SIGPIPE, SIG_IGN);
  // Orphans of our children (a service that double-forks) are re-parented to us rather
  // than to PID 1, so we reap them and nothing escapes supervision silently.
  if (::prctl(PR_SET_CHILD_SUBREAPER, 1) != 0) {
    spdlog::warn("PR_SET_CHILD_SUBREAPER: {} (orphaned grandchildren go to PID 1)",
                 std::strerror(errno));
  }
  return true;
}

int Supervisor::run() {
  if (!setup_signals()) return 1;

  spdlog::info(
      "supervising {} processes (restart backoff {}..{} ms, reset after {} ms, "
      "stop timeout {} ms)",
      children_.size(), spec_.restart_backoff.initial.count(), spec_.restart_backoff.max.count(),
      spec_.restart_backoff.reset_after.count(), spec_.stop_timeout.count());
  if (!cleaner_.tool.empty()) {
    spdlog::info("`{} shm clean` runs before each restart", cleaner_.tool.string());
  } else if (spec_.fastdds_shm_clean) {
    spdlog::info(
        "fastdds is not on PATH: Fast DDS shared-memory files are not cleaned "
        "before restarts");
  }

  // Processes start in file order, each start_delay_ms after the previous one.
  auto start_at = Clock::now();
  for (auto& child : children_) {
    start_at += child.spec.start_delay;
    child.start_at = start_at;
    child.status.state = ProcessState::kPending;
  }

  int exit_code = 0;
  std::vector<pollfd> fds;
  for (;;) {
    const auto now = Clock::now();
    if (!stopping_) start_due_children(now);
    if (cleaner_.pid > 0 && now >= cleaner_.deadline) {
      spdlog::warn("fastdds shm clean (pid {}) still running after {} s: killing it", cleaner_.pid,
                   kCleanerTimeout.count());
      ::kill(-cleaner_.pid, SIGKILL);
      cleaner_.deadline = Clock::time_point::max();
    }
    if (stopping_ && !kill_sent_ && now >= stop_deadline_) kill_remaining();
    if (status_dirty_) write_status();

    if (stopping_ && !anything_alive()) break;
    if (!stopping_ && all_ended() && !anything_alive()) {
      const bool any_failed = std::any_of(children_.begin(), children_.end(), [](const Child& c) {
        return c.status.state == ProcessState::kFailed;
      });
      exit_code = any_failed ? 1 : 0;
      spdlog::info("every process has ended and none is to be restarted: exiting with {}",
                   exit_code);
      break;
    }

    fds.clear();
    fds.push_back({signal_fd_, POLLIN, 0});
    for (const auto& relay : relays_) fds.push_back({relay->fd, POLLIN, 0});
    const int ready = ::poll(fds.data(), fds.size(), poll_timeout_ms(Clock::now()));
    if (ready < 0 && errno != EINTR) {
      spdlog::critical("poll: {}; stopping", std::strerror(errno));
      if (!stopping_) begin_stop(0);
      kill_remaining();
    }
    if (ready > 0 && (fds[0].revents & POLLIN) != 0) handle_signals();
    // Reap on every wake-up, not only on SIGCHLD: cheap, and robust against a
    // coalesced signal.
    reap_children();
    if (ready > 0) {
      // fds[i + 1] belongs to relays_[i]; drain_relay may close a relay, so remove
      // the finished ones after the pass.
      for (std::size_t i = 0; i + 1 < fds.size(); ++i) {
        if ((fds[i + 1].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
          drain_relay(*relays_[i], /*until_eof=*/false);
        }
      }
      relays_.erase(std::remove_if(relays_.begin(), relays_.end(),
                                   [](const std::unique_ptr<Relay>& r) { return r->fd < 0; }),
                    relays_.end());
    }
  }

  reap_adopted_orphans();
  drain_all_relays();
  const auto status = render_status(::getpid(), "exited", [this] {
    std::vector<ProcessStatus> list;
    for (const auto& child : children_) list.push_back(child.status);
    return list;
  }());
  if (!options_.status_file.empty()) write_file_atomically(options_.status_file, status);
  spdlog::info("all processes reaped; supervisor exits");
  return exit_code;
}

void Supervisor::handle_signals() {
  signalfd_siginfo info{};
  for (;;) {
    const ssize_t n = ::read(signal_fd_, &info, sizeof info);
    if (n < 0 && errno == EINTR) continue;
    if (n != static_cast<ssize_t>(sizeof info)) return;  // EAGAIN: all read
    const int signal = static_cast<int>(info.ssi_signo);
    if (signal == SIGCHLD) continue;  // reap_children() runs after every wake-up
    if (!stopping_) {
      begin_stop(signal);
    } else if (!kill_sent_) {
      spdlog::warn("{} again while stopping: killing the remaining processes now",
                   signal_name(signal));
      kill_remaining();
    }
  }
}

void Supervisor::begin_stop(int signal) {
  stopping_ = true;
  stop_deadline_ = Clock::now() + spec_.stop_timeout;
  std::size_t running = 0;
  for (auto& child : children_) {
    if (child.status.pid > 0) {
      // The whole group: the service and anything it started.
      ::kill(-child.status.pid, SIGTERM);
      ++running;
    } else {
      child.status.state = ProcessState::kStopped;
      child.status.backoff_ms = 0;
      child.start_at.reset();
    }
  }
  if (cleaner_.pid > 0) ::kill(-cleaner_.pid, SIGTERM);
  cleaner_.rerun = false;
  spdlog::info("{}: stopping {} running process(es) (SIGTERM, SIGKILL after {} ms)",
               signal != 0 ? signal_name(signal) : std::string("stop"), running,
               spec_.stop_timeout.count());
  status_dirty_ = true;
}

void Supervisor::kill_remaining() {
  kill_sent_ = true;
  for (const auto& child : children_) {
    if (child.status.pid > 0) {
      spdlog::warn("{} (pid {}) did not stop within {} ms: SIGKILL", child.spec.name,
                   child.status.pid, spec_.stop_timeout.count());
      ::kill(-child.status.pid, SIGKILL);
    }
  }
  if (cleaner_.pid > 0) ::kill(-cleaner_.pid, SIGKILL);
}

void Supervisor::reap_children() {
  for (;;) {
    siginfo_t info{};
    // WNOWAIT leaves the child a zombie while we look: its pid, and so its process
    // group id, cannot be reused until we reap it below, so the group kill is safe.
    if (::waitid(P_ALL, 0, &info, WEXITED | WNOHANG | WNOWAIT) != 0) {
      if (errno == EINTR) continue;
      return;  // ECHILD: no children at all
    }
    const pid_t pid = info.si_pid;
    if (pid == 0) return;  // children exist, none has exited

    auto child = std::find_if(children_.begin(), children_.end(),
                              [pid](const Child& c) { return c.status.pid == pid; });
    const bool is_cleaner = pid == cleaner_.pid;
    // Whatever the process left running in its group dies with it, as under systemd's
    // KillMode=control-group: a restarted service must not meet its own leftovers.
    if (child != children_.end() || is_cleaner) ::kill(-pid, SIGKILL);

    int status = 0;
    rusage usage{};
    while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
    }
    if (child != children_.end()) {
      const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      on_child_exit(*child, describe_wait_status(status), clean, &usage);
    } else if (is_cleaner) {
      on_cleaner_exit(status);
    } else {
      spdlog::debug("reaped adopted orphan pid {} ({})", pid, describe_wait_status(status));
    }
  }
}

void Supervisor::reap_adopted_orphans() {
  // As a subreaper we inherit the orphans of our children: the other members of a
  // process group we killed, which may still be dying when the last known child is
  // reaped, and anything a child daemonised. Leaving them would hand them on to our own
  // parent, so wait for them, and kill those that do not go on their own.
  const auto start = Clock::now();
  bool killed = false;
  for (;;) {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      spdlog::debug("reaped adopted orphan pid {} ({})", pid, describe_wait_status(status));
      continue;
    }
    if (pid < 0 && errno == EINTR) continue;
    if (pid < 0) return;  // ECHILD: nothing left
    const auto now = Clock::now();
    if (!killed && now - start >= kOrphanGrace) {
      for (const pid_t orphan : own_children()) {
        spdlog::warn("adopted orphan pid {} still running at exit: SIGKILL", orphan);
        ::kill(orphan, SIGKILL);
      }
      killed = true;
    }
    if (now - start >= kOrphanGrace + kOrphanKillWait) {
      spdlog::error("adopted orphans still not reaped after SIGKILL; leaving them");
      return;
    }
    // Wait for the next SIGCHLD (through the signalfd), at most 50 ms.
    pollfd fd{signal_fd_, POLLIN, 0};
    if (::poll(&fd, 1, 50) > 0) {
      signalfd_siginfo info{};
      while (::read(signal_fd_, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
      }
    }
  }
}

void Supervisor::on_child_exit(Child& child, const std::string& how_exited, bool clean, const rusage* cpu) {
  const auto now = Clock::now();
  const auto ran = now - child.started_at;
  const pid_t pid = child.status.pid;
  child.status.pid = 0;
  child.status.last_exit = how_exited;
  auto to_s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  child.status.last_cpu_user_s = cpu != nullptr ? to_s(cpu->ru_utime) : 0.0;
  child.status.last_cpu_system_s = cpu != nullptr ? to_s(cpu->ru_stime) : 0.0;
  // What the log says of the exit: how, and the CPU time the run took.
  const std::string how =
      cpu == nullptr ? how_exited
                     : fmt::format("{} (CPU {:.2f} s user + {:.2f} s system)", how_exited,
                                   child.status.last_cpu_user_s, child.status.last_cpu_system_s);
  status_dirty_ = true;

  if (stopping_) {
    child.status.state = ProcessState::kStopped;
    spdlog::info("{} (pid {}) stopped: {} after {:.2f} s", child.spec.name, pid, how, seconds(ran));
    return;
  }

  const auto policy = child.spec.restart;
  const bool restart =
      policy == RestartPolicy::kAlways || (policy == RestartPolicy::kOnFailure && !clean);
  if (!restart) {
    child.status.state = clean ? ProcessState::kStopped : ProcessState::kFailed;
    const auto level = clean ? spdlog::level::info : spdlog::level::err;
    spdlog::log(level,
                "{} (pid {}) exited: {} after {:.2f} s; restart policy \"{}\": not "
                "restarted",
                child.spec.name, pid, how, seconds(ran), to_string(policy));
    return;
  }

  const auto delay =
      child.backoff.next_delay(std::chrono::duration_cast<std::chrono::milliseconds>(ran));
  child.status.state = ProcessState::kBackoff;
  child.status.backoff_ms = delay.count();
  child.start_at = now + delay;
  child.clean_ticket = request_shm_clean();
  const auto level = clean ? spdlog::level::info : spdlog::level::warn;
  spdlog::log(level, "{} (pid {}) exited: {} after {:.2f} s; restarting in {} ms", child.spec.name,
              pid, how, seconds(ran), delay.count());
}

void Supervisor::start_due_children(Clock::time_point now) {
  for (auto& child : children_) {
    if (!child.start_at || now < *child.start_at) continue;
    if (cleaner_.finished < child.clean_ticket) continue;  // cleaner exit wakes us up
    start_child(child);
  }
}

void Supervisor::start_child(Child& child) {
  const bool is_restart = child.status.state == ProcessState::kBackoff;
  child.start_at.reset();

  int output_fd = -1;
  int relay_fd = -1;
  if (!options_.log_dir.empty()) {
    const auto file = options_.log_dir / (child.spec.name + ".log");
    output_fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (output_fd < 0) {
      spdlog::error("{}: cannot open {}: {}; its output goes to /dev/null", child.spec.name,
                    file.string(), std::strerror(errno));
    } else {
      const std::string banner =
          "---- avf-supervisor: " + wall_clock_now() + " " +
          (is_restart ? "restart " + std::to_string(child.status.restarts + 1)
                      : std::string("start")) +
          " of " + child.spec.name + " ----\n";
      [[maybe_unused]] const auto n = ::write(output_fd, banner.data(), banner.size());
    }
  } else {
    int pipe_fds[2];
    if (::pipe2(pipe_fds, O_CLOEXEC) != 0) {
      spdlog::error("{}: pipe2: {}; its output goes to /dev/null", child.spec.name,
                    std::strerror(errno));
    } else {
      relay_fd = pipe_fds[0];
      output_fd = pipe_fds[1];
      ::fcntl(relay_fd, F_SETFL, ::fcntl(relay_fd, F_GETFL) | O_NONBLOCK);
    }
  }

  SpawnRequest request;
  request.executable = child.spec.resolved_executable;
  request.argv = child.argv;
  request.envp = child.envp;
  request.output_fd = output_fd;
  const SpawnResult result = spawn_child(request);
  if (output_fd >= 0) ::close(output_fd);  // the child holds its own copy

  if (result.pid < 0) {
    if (relay_fd >= 0) ::close(relay_fd);
    spdlog::error("{}: {}", child.spec.name, result.error);
    child.started_at = Clock::now();
    child.status.state = ProcessState::kRunning;  // so the exit below follows the policy
    on_child_exit(child, "start failed: " + result.error, /*clean=*/false);
    return;
  }
  if (relay_fd >= 0) {
    relays_.push_back(
        std::make_unique<Relay>(Relay{relay_fd, LinePrefixer("[" + child.spec.name + "] ")}));
  }

  child.started_at = Clock::now();
  child.status.pid = result.pid;
  child.status.state = ProcessState::kRunning;
  child.status.backoff_ms = 0;
  status_dirty_ = true;
  if (is_restart) {
    ++child.status.restarts;
    spdlog::warn("{} restarted (pid {}, restart {})", child.spec.name, result.pid,
                 child.status.restarts);
  } else {
    std::string command = child.spec.resolved_executable.string();
    for (const auto& arg : child.spec.args) command += " " + arg;
    spdlog::info("{} started (pid {}): {}", child.spec.name, result.pid, command);
  }
}

std::uint64_t Supervisor::request_shm_clean() {
  if (cleaner_.tool.empty()) return 0;
  if (cleaner_.pid > 0) {
    // The run under way may have looked at /dev/shm before this death: run once more.
    cleaner_.rerun = true;
    return cleaner_.started + 1;
  }
  start_cleaner_run();
  return cleaner_.started;
}

void Supervisor::start_cleaner_run() {
  ++cleaner_.started;
  SpawnRequest request;
  request.executable = cleaner_.tool;
  request.argv = {cleaner_.tool.string(), "shm", "clean"};
  request.envp = merge_environment(current_environment(), spec_.environment, {});
  const SpawnResult result = spawn_child(request);
  if (result.pid < 0) {
    spdlog::warn("fastdds shm clean: {} (restarting without it)", result.error);
    cleaner_.finished = cleaner_.started;
    return;
  }
  cleaner_.pid = result.pid;
  cleaner_.deadline = Clock::now() + kCleanerTimeout;
}

void Supervisor::on_cleaner_exit(int status) {
  if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
    spdlog::warn("fastdds shm clean failed ({}); restarting anyway", describe_wait_status(status));
  } else {
    spdlog::debug("fastdds shm clean done");
  }
  cleaner_.pid = 0;
  cleaner_.finished = cleaner_.started;
  if (cleaner_.rerun && !stopping_) {
    cleaner_.rerun = false;
    start_cleaner_run();
  }
}

void Supervisor::write_stderr(const std::string& text) const {
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(STDERR_FILENO, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // stderr gone: drop the output rather than block or die
    written += static_cast<std::size_t>(n);
  }
}

void Supervisor::drain_relay(Relay& relay, bool until_eof) {
  char buffer[kReadChunk];
  std::string out;
  // Bounded per wake-up so one chatty child cannot starve the loop.
  for (int chunk = 0; chunk < 16 || until_eof; ++chunk) {
    const ssize_t n = ::read(relay.fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EAGAIN && !until_eof) break;
    if (n <= 0) {
      // End of file (every writer closed), or EAGAIN at shutdown: a grandchild that
      // still holds the pipe must not keep the supervisor from exiting.
      relay.prefixer.finish(out);
      ::close(relay.fd);
      relay.fd = -1;
      break;
    }
    relay.prefixer.feed(std::string_view(buffer, static_cast<std::size_t>(n)), out);
  }
  write_stderr(out);
}

void Supervisor::drain_all_relays() {
  for (auto& relay : relays_) {
    if (relay->fd >= 0) drain_relay(*relay, /*until_eof=*/true);
  }
  relays_.clear();
}

int Supervisor::poll_timeout_ms(Clock::time_point now) const {
  auto next = Clock::time_point::max();
  if (!stopping_) {
    for (const auto& child : children_) {
      if (child.start_at && cleaner_.finished >= child.clean_ticket) {
        next = std::min(next, *child.start_at);
      }
    }
  }
  if (cleaner_.pid > 0) next = std::min(next, cleaner_.deadline);
  if (stopping_ && !kill_sent_) next = std::min(next, stop_deadline_);
  if (next == Clock::time_point::max()) return -1;
  if (next <= now) return 0;
  // Round up: waking a millisecond early would only spin once more.
  const auto wait = std::chrono::ceil<std::chrono::milliseconds>(next - now).count();
  return static_cast<int>(std::min<std::int64_t>(wait, 60'000));
}

bool Supervisor::anything_alive() const {
  return cleaner_.pid > 0 || std::any_of(children_.begin(), children_.end(),
                                         [](const Child& c) { return c.status.pid > 0; });
}

bool Supervisor::all_ended() const {
  return std::all_of(children_.begin(), children_.end(), [](const Child& c) {
    return c.status.state == ProcessState::kStopped || c.status.state == ProcessState::kFailed;
  });
}

void Supervisor::write_status() {
  status_dirty_ = false;
  if (options_.status_file.empty()) return;
  std::vector<ProcessStatus> list;
  list.reserve(children_.size());
  for (const auto& child : children_) list.push_back(child.status);
  const auto error = write_file_atomically(
      options_.status_file, render_status(::getpid(), stopping_ ? "stopping" : "running", list));
  if (!error.empty() && !status_write_failed_) {
    spdlog::error("status file: {} (reported once)", error);
  }
  status_write_failed_ = !error.empty();
}

}  // namespace avf::supervisor
