#include "child_process.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

extern char** environ;

namespace avf::supervisor {

namespace {

// Variables that systemd sets for the supervisor's own unit.
bool belongs_to_supervisor_unit(std::string_view name) {
  return name == "NOTIFY_SOCKET" || name == "WATCHDOG_PID" || name == "WATCHDOG_USEC" ||
         name.rfind("LISTEN_", 0) == 0;
}

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { reset(); }
  [[nodiscard]] int get() const { return fd_; }
  void reset() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_;
};

}  // namespace

std::vector<std::string> current_environment() {
  std::vector<std::string> out;
  for (char** entry = environ; entry != nullptr && *entry != nullptr; ++entry) {
    out.emplace_back(*entry);
  }
  return out;
}

std::vector<std::string> merge_environment(const std::vector<std::string>& inherited,
                                           const std::map<std::string, std::string>& common,
                                           const std::map<std::string, std::string>& specific) {
  std::map<std::string, std::string> merged;
  for (const auto& entry : inherited) {
    const auto eq = entry.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    const auto name = entry.substr(0, eq);
    if (belongs_to_supervisor_unit(name)) continue;
    merged[name] = entry.substr(eq + 1);
  }
  for (const auto& [name, value] : common) merged[name] = value;
  for (const auto& [name, value] : specific) merged[name] = value;
  std::vector<std::string> out;
  out.reserve(merged.size());
  for (const auto& [name, value] : merged) out.push_back(name + "=" + value);
  return out;
}

SpawnResult spawn_child(const SpawnRequest& request) {
  // Everything the child needs is prepared before fork: after it, only
  // async-signal-safe calls.
  std::vector<char*> argv;
  argv.reserve(request.argv.size() + 1);
  for (const auto& arg : request.argv) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  std::vector<char*> envp;
  envp.reserve(request.envp.size() + 1);
  for (const auto& entry : request.envp) envp.push_back(const_cast<char*>(entry.c_str()));
  envp.push_back(nullptr);

  Fd dev_null(::open("/dev/null", O_RDWR | O_CLOEXEC));
  if (dev_null.get() < 0)
    return {-1, std::string("cannot open /dev/null: ") + std::strerror(errno)};
  const int output_fd = request.output_fd >= 0 ? request.output_fd : dev_null.get();

  int exec_status_pipe[2];
  if (::pipe2(exec_status_pipe, O_CLOEXEC) != 0) {
    return {-1, std::string("pipe2: ") + std::strerror(errno)};
  }
  Fd status_read(exec_status_pipe[0]);
  Fd status_write(exec_status_pipe[1]);

  sigset_t empty_mask;
  sigemptyset(&empty_mask);
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid < 0) return {-1, std::string("fork: ") + std::strerror(errno)};

  if (pid == 0) {
    // Child.
    int error = 0;
    const auto fail = [&](int err) {
      error = err;
      [[maybe_unused]] const auto n = ::write(status_write.get(), &error, sizeof error);
      ::_exit(127);
    };
    if (::setpgid(0, 0) != 0) fail(errno);
    if (::prctl(PR_SET_PDEATHSIG, request.parent_death_signal) != 0) fail(errno);
    // The supervisor may have died between fork and prctl: then nobody would signal us.
    if (::getppid() != parent) ::_exit(127);
    struct sigaction default_action {};
    default_action.sa_handler = SIG_DFL;
    sigemptyset(&default_action.sa_mask);
    // Every disposition back to default, not only those the supervisor changed: an
    // ignored SIGINT or SIGHUP inherited from the supervisor's own parent (a background
    // shell job, nohup) must not make a service deaf to it.
    for (int signal = 1; signal < NSIG; ++signal) {
      ::sigaction(signal, &default_action, nullptr);  // fails harmlessly for KILL, STOP
    }
    ::sigprocmask(SIG_SETMASK, &empty_mask, nullptr);
    if (::dup2(dev_null.get(), STDIN_FILENO) < 0) fail(errno);
    if (::dup2(output_fd, STDOUT_FILENO) < 0) fail(errno);
    if (::dup2(output_fd, STDERR_FILENO) < 0) fail(errno);
    ::execve(request.executable.c_str(), argv.data(), envp.data());
    fail(errno);
  }

  // Parent. Set the group here too: whichever of the two runs first, the group exists
  // before the supervisor could signal it.
  ::setpgid(pid, pid);
  status_write.reset();
  int child_errno = 0;
  ssize_t n;
  do {
    n = ::read(status_read.get(), &child_errno, sizeof child_errno);
  } while (n < 0 && errno == EINTR);
  if (n == 0) return {pid, {}};  // the pipe closed on exec: the program runs

  // The child reported why it could not exec; reap it now.
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (n == static_cast<ssize_t>(sizeof child_errno)) {
    return {-1,
            "cannot execute " + request.executable.string() + ": " + std::strerror(child_errno)};
  }
  return {-1, "cannot execute " + request.executable.string() + ": child failed before exec"};
}

}  // namespace avf::supervisor
