// Starting a child (deploy/supervisor/child_process.hpp): environment merging, process
// group, signal state, exec failures.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <fstream>
#include <sstream>
#include <string>

#include "child_process.hpp"

namespace avf::supervisor {
namespace {

std::string read_all(int fd) {
  std::string out;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    out.append(buffer, static_cast<std::size_t>(n));
  }
  return out;
}

// The value of a "Name:\tvalue" line of /proc/<pid>/status text.
std::string status_field(const std::string& status, const std::string& name) {
  std::istringstream in(status);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(name + ":", 0) == 0) {
      const auto value = line.find_first_not_of(" \t", name.size() + 1);
      return value == std::string::npos ? "" : line.substr(value);
    }
  }
  return "<missing>";
}

int wait_for(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

TEST(MergeEnvironment, LaterLayersWinAndSystemdVariablesAreDropped) {
  const auto env = merge_environment(
      {"PATH=/bin", "AVF_DOMAIN_ID=3", "NOTIFY_SOCKET=/run/systemd/notify", "WATCHDOG_USEC=5000000",
       "WATCHDOG_PID=1", "LISTEN_FDS=1", "SHARED=inherited", "EMPTY="},
      {{"SHARED", "common"}, {"ONLY_COMMON", "c"}}, {{"ONLY_COMMON", "specific"}});
  EXPECT_EQ(env, (std::vector<std::string>{"AVF_DOMAIN_ID=3", "EMPTY=", "ONLY_COMMON=specific",
                                           "PATH=/bin", "SHARED=common"}));
}

TEST(SpawnChild, ChildLeadsItsOwnGroupWithCleanSignalState) {
  // Block and ignore signals here as the supervisor does; the child must not inherit that.
  sigset_t block, previous;
  sigemptyset(&block);
  sigaddset(&block, SIGTERM);
  sigaddset(&block, SIGCHLD);
  ASSERT_EQ(::sigprocmask(SIG_BLOCK, &block, &previous), 0);
  const auto previous_pipe = std::signal(SIGPIPE, SIG_IGN);

  int fds[2];
  ASSERT_EQ(::pipe2(fds, O_CLOEXEC), 0);
  SpawnRequest request;
  request.executable = "/bin/cat";
  request.argv = {"cat", "/proc/self/status"};
  request.envp = {"PATH=/bin"};
  request.output_fd = fds[1];
  const auto result = spawn_child(request);
  ::close(fds[1]);
  ::sigprocmask(SIG_SETMASK, &previous, nullptr);
  std::signal(SIGPIPE, previous_pipe);
  ASSERT_GT(result.pid, 0) << result.error;

  const std::string status = read_all(fds[0]);
  ::close(fds[0]);
  const int wait_status = wait_for(result.pid);
  EXPECT_TRUE(WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0);
  EXPECT_EQ(status_field(status, "SigBlk"), "0000000000000000");
  EXPECT_EQ(status_field(status, "SigIgn"), "0000000000000000");
  // NSpgid is not in every kernel's status; the pgid check is in the next test.
  EXPECT_EQ(status_field(status, "Pid"), std::to_string(result.pid));
}

TEST(SpawnChild, ChildIsAProcessGroupLeaderWithStdinFromDevNull) {
  int fds[2];
  ASSERT_EQ(::pipe2(fds, O_CLOEXEC), 0);
  SpawnRequest request;
  request.executable = "/bin/sh";
  // Prints its pid, its process group and what its stdin is; then reads stdin, which
  // must end at once (/dev/null) rather than block on the test's terminal.
  request.argv = {"sh", "-c", "echo $$ $(ps -o pgid= -p $$) $(readlink /proc/self/fd/0); cat"};
  request.envp = {"PATH=/usr/bin:/bin"};
  request.output_fd = fds[1];
  const auto result = spawn_child(request);
  ::close(fds[1]);
  ASSERT_GT(result.pid, 0) << result.error;
  const std::string output = read_all(fds[0]);
  ::close(fds[0]);
  wait_for(result.pid);
  std::istringstream in(output);
  pid_t pid = 0, pgid = 0;
  std::string stdin_target;
  in >> pid >> pgid >> stdin_target;
  EXPECT_EQ(pid, result.pid) << output;
  EXPECT_EQ(pgid, result.pid) << output;
  EXPECT_EQ(stdin_target, "/dev/null") << output;
}

TEST(SpawnChild, ExecFailureIsReportedAndTheChildReaped) {
  char path[] = "/tmp/avf-not-executable-XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);  // mode 0600: not executable
  SpawnRequest request;
  request.executable = path;
  request.argv = {path};
  const auto result = spawn_child(request);
  ::unlink(path);
  EXPECT_EQ(result.pid, -1);
  EXPECT_NE(result.error.find("Permission denied"), std::string::npos) << result.error;
  // Reaped already: the test process has no child left.
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
}

}  // namespace
}  // namespace avf::supervisor
