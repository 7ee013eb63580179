// avf-supervisor as a process: runs it on launch files of harmless real processes
// (sleep, sh) and watches its status file, its stderr and its exit.
//
// The test process makes itself a child subreaper, so anything the supervisor leaves
// behind is re-parented to the test, which then checks that it has no children left.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#ifndef AVF_SUPERVISOR_EXE
#error "AVF_SUPERVISOR_EXE must name the avf-supervisor binary"
#endif
#ifndef AVF_SOURCE_DIR
#error "AVF_SOURCE_DIR must point at the source tree"
#endif

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;
using namespace std::chrono_literals;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  // Through rdbuf(), not istreambuf_iterator: GCC 12 -O2 -Wnull-dereference warns about the latter.
  std::ostringstream buffer;
  if (in) buffer << in.rdbuf();
  return buffer.str();
}

void write_file(const fs::path& path, const std::string& content, bool executable = false) {
  std::ofstream(path) << content;
  if (executable)
    fs::permissions(path, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec);
}

bool alive(pid_t pid) { return pid > 0 && ::kill(pid, 0) == 0; }

// Polls `condition` every 5 ms until it holds or `timeout` passes.
bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return condition();
}

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "avf-supervisor-test-XXXXXX").string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// One run of avf-supervisor, its stdout and stderr captured in files.
class SupervisorProcess {
 public:
  SupervisorProcess(const std::vector<std::string>& args,
                    const std::map<std::string, std::string>& env, const fs::path& dir)
      : stdout_file_(dir / "supervisor.stdout"), stderr_file_(dir / "supervisor.stderr") {
    std::map<std::string, std::string> merged;
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string entry = *e;
      const auto eq = entry.find('=');
      if (eq != std::string::npos) merged[entry.substr(0, eq)] = entry.substr(eq + 1);
    }
    for (const auto& [k, v] : env) merged[k] = v;
    std::vector<std::string> env_entries;
    for (const auto& [k, v] : merged) env_entries.push_back(k + "=" + v);
    std::vector<std::string> argv_strings{AVF_SUPERVISOR_EXE};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    std::vector<char*> argv, envp;
    for (auto& s : argv_strings) argv.push_back(s.data());
    argv.push_back(nullptr);
    for (auto& s : env_entries) envp.push_back(s.data());
    envp.push_back(nullptr);

    started_ = Clock::now();
    pid_ = ::fork();
    if (pid_ == 0) {
      const int out = ::open(stdout_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(stderr_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(out, STDOUT_FILENO);
      ::dup2(err, STDERR_FILENO);
      ::execve(AVF_SUPERVISOR_EXE, argv.data(), envp.data());
      ::_exit(126);
    }
  }

  ~SupervisorProcess() {
    if (!exit_status_ && pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }

  [[nodiscard]] pid_t pid() const { return pid_; }

  // The wait status once it exited within `timeout`, else std::nullopt.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    if (exit_status_) return exit_status_;
    wait_until(
        [&] {
          int status = 0;
          if (::waitpid(pid_, &status, WNOHANG) == pid_) exit_status_ = status;
          return exit_status_.has_value();
        },
        timeout);
    return exit_status_;
  }

  // Exit code (or -1 for death by signal or timeout).
  int exit_code(std::chrono::milliseconds timeout) {
    const auto status = wait_exit(timeout);
    if (!status || !WIFEXITED(*status)) return -1;
    return WEXITSTATUS(*status);
  }

  [[nodiscard]] std::string stderr_text() const { return read_file(stderr_file_); }
  [[nodiscard]] std::string stdout_text() const { return read_file(stdout_file_); }

 private:
  fs::path stdout_file_;
  fs::path stderr_file_;
  pid_t pid_ = -1;
  Clock::time_point started_;
  std::optional<int> exit_status_;
};

std::optional<json> read_status(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  try {
    return json::parse(in);
  } catch (const json::exception&) {
    return std::nullopt;  // never expected: the file is replaced atomically
  }
}

const json* find_process(const json& status, const std::string& name) {
  for (const auto& p : status.at("processes")) {
    if (p.at("name") == name) return &p;
  }
  return nullptr;
}

class SupervisorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // Orphans of the supervisor's children come to us, so a leak is visible.
    ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0);
    bin_ = dir_.path() / "bin";
    fs::create_directory(bin_);
    config_ = dir_.path() / "config";
    fs::create_directories(config_ / "qos");
    status_file_ = dir_.path() / "status.json";
    shm_log_ = dir_.path() / "fastdds-calls.log";
    // A stand-in for the Fast DDS tool: records each call, so the test can count them.
    write_file(bin_ / "fastdds", "#!/bin/sh\necho \"$*\" >> '" + shm_log_.string() + "'\n", true);
  }

  fs::path write_launch(const std::string& text) {
    const auto file = dir_.path() / "launch.json";
    write_file(file, text);
    return file;
  }

  // Environment for the supervisor: our fastdds stand-in first on PATH.
  [[nodiscard]] std::map<std::string, std::string> env_with_stub_fastdds() const {
    return {{"PATH", bin_.string() + ":/usr/bin:/bin"}};
  }

  std::vector<std::string> args_for(const fs::path& launch) const {
    return {"--launch",     launch.string(),  "--bin-dir",     bin_.string(),
            "--config-dir", config_.string(), "--status-file", status_file_.string()};
  }

  // No process the supervisor started may be left, nor may the test have any child
  // (an orphan would have been re-parented to it).
  void expect_nothing_left(const std::set<pid_t>& pids) {
    for (const pid_t pid : pids) EXPECT_FALSE(alive(pid)) << "pid " << pid << " still alive";
    errno = 0;
    const pid_t leftover = ::waitpid(-1, nullptr, WNOHANG);
    EXPECT_EQ(leftover, -1) << "the test process has a child left: pid " << leftover;
    EXPECT_EQ(errno, ECHILD);
  }

  TempDir dir_;
  fs::path bin_, config_, status_file_, shm_log_;
};

// The main scenario of the brief: a long-running process killed from outside comes back
// within 3 s with a new pid; a crash-looping one is restarted with doubling delays that
// stop at max; SIGTERM stops everything and the supervisor exits 0.
TEST_F(SupervisorTest, RestartsKilledAndCrashingProcessesWithGrowingBackoffThenStops) {
  write_file(bin_ / "crash.sh", "#!/bin/sh\nsleep 0.2\nexit 1\n", true);
  const auto launch = write_launch(R"({
    "processes": [
      {"name": "sleeper", "executable": "sleep", "args": ["1000"], "restart": "on-failure"},
      {"name": "crasher", "executable": "crash.sh", "restart": "on-failure"}],
    "restart_backoff_ms": {"initial": 100, "max": 800, "reset_after_ms": 10000},
    "stop_timeout_ms": 1500})");
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());

  json status;
  const auto read = [&] {
    auto s = read_status(status_file_);
    if (s) status = *s;
    return s.has_value();
  };
  ASSERT_TRUE(wait_until(
      [&] {
        return read() && (*find_process(status, "sleeper"))["state"] == "running" &&
               (*find_process(status, "crasher"))["state"] == "running";
      },
      3s))
      << supervisor.stderr_text();
  std::set<pid_t> all_pids;
  const pid_t sleeper_pid = (*find_process(status, "sleeper"))["pid"];
  ASSERT_GT(sleeper_pid, 0);
  all_pids.insert(sleeper_pid);

  // Kill the sleeper from outside; meanwhile watch the crasher. Observations are keyed
  // by the restart count in the status file, so a state missed between two polls only
  // leaves a gap instead of shifting everything after it.
  ASSERT_EQ(::kill(sleeper_pid, SIGKILL), 0);
  const auto killed_at = Clock::now();
  std::optional<double> sleeper_back_ms;
  json sleeper_after;

  constexpr int kRestartsToWatch = 5;
  std::map<int, Clock::time_point> crasher_started;  // restart count → first seen running
  std::map<int, Clock::time_point> crasher_backoff;  // restart count → first seen in backoff
  const auto deadline = Clock::now() + 15s;
  while (Clock::now() < deadline &&
         (crasher_started.count(kRestartsToWatch) == 0 || !sleeper_back_ms)) {
    std::this_thread::sleep_for(2ms);
    if (!read()) continue;
    const auto now = Clock::now();
    const auto& sleeper = *find_process(status, "sleeper");
    if (!sleeper_back_ms && sleeper["state"] == "running" && sleeper["pid"] != sleeper_pid) {
      sleeper_back_ms = ms_since(killed_at);
      sleeper_after = sleeper;
      all_pids.insert(sleeper["pid"].get<pid_t>());
    }
    const auto& crasher = *find_process(status, "crasher");
    const int restarts = crasher["restarts"];
    if (crasher["pid"].get<pid_t>() > 0) all_pids.insert(crasher["pid"].get<pid_t>());
    if (crasher["state"] == "running") crasher_started.emplace(restarts, now);
    if (crasher["state"] == "backoff") crasher_backoff.emplace(restarts, now);
  }

  // The killed sleeper: back within 3 s, new pid, one restart, its death recorded.
  ASSERT_TRUE(sleeper_back_ms) << supervisor.stderr_text();
  EXPECT_LT(*sleeper_back_ms, 3000.0);
  EXPECT_EQ(sleeper_after["restarts"], 1);
  EXPECT_EQ(sleeper_after["last_exit"], "signal 9 (SIGKILL)");

  // The crasher: the delays the supervisor announced double and stop at max...
  ASSERT_EQ(crasher_started.count(kRestartsToWatch), 1u) << supervisor.stderr_text();
  std::vector<int> announced;
  {
    const std::string log = supervisor.stderr_text();
    const std::string marker = "crasher (pid ";
    for (auto at = log.find(marker); at != std::string::npos; at = log.find(marker, at + 1)) {
      const auto line = log.substr(at, log.find('\n', at) - at);
      const auto in = line.find("restarting in ");
      if (in != std::string::npos) announced.push_back(std::stoi(line.substr(in + 14)));
    }
  }
  ASSERT_GE(announced.size(), static_cast<std::size_t>(kRestartsToWatch));
  EXPECT_EQ(std::vector<int>(announced.begin(), announced.begin() + kRestartsToWatch),
            (std::vector<int>{100, 200, 400, 800, 800}));

  // ...and so did what happened. Each run lasts 0.2 s, so the start-to-start intervals
  // are about 300, 400, 600, 1000, 1000 ms: they grow until the delay reaches max.
  std::map<int, double> interval_ms;  // restart k: start of run k-1 → start of run k
  std::map<int, double> down_ms;      // restart k: first sight of backoff → start of run k
  std::string timeline;
  for (int k = 1; k <= kRestartsToWatch; ++k) {
    const auto ms = [](Clock::duration d) {
      return std::chrono::duration<double, std::milli>(d).count();
    };
    if (crasher_started.count(k) && crasher_started.count(k - 1)) {
      interval_ms[k] = ms(crasher_started[k] - crasher_started[k - 1]);
    }
    if (crasher_started.count(k) && crasher_backoff.count(k - 1)) {
      down_ms[k] = ms(crasher_started[k] - crasher_backoff[k - 1]);
    }
    timeline += "restart " + std::to_string(k) + ": interval " +
                (interval_ms.count(k) ? std::to_string(static_cast<int>(interval_ms[k])) : "?") +
                " ms, down " +
                (down_ms.count(k) ? std::to_string(static_cast<int>(down_ms[k])) : "?") + " ms\n";
  }
  std::cout << "crasher timeline (announced 100, 200, 400, 800, 800 ms):\n" << timeline;
  // The polls are 2 ms apart; a missed state leaves a gap, but most must be measured.
  EXPECT_GE(interval_ms.size(), 4u) << timeline;
  EXPECT_GE(down_ms.size(), 4u) << timeline;
  for (int k = 2; k <= 4; ++k) {
    if (interval_ms.count(k) && interval_ms.count(k - 1)) {
      EXPECT_GT(interval_ms[k], interval_ms[k - 1] + 40.0) << timeline;
    }
  }
  if (interval_ms.count(5)) {
    EXPECT_GE(interval_ms[5], 800.0 + 150.0) << timeline;
  }
  for (const auto& [k, down] : down_ms) {
    // Never shorter than announced (less poll slack), never much above max.
    EXPECT_GE(down, announced[static_cast<std::size_t>(k - 1)] - 30.0) << timeline;
    EXPECT_LE(down, 800.0 + 300.0) << timeline;
  }
  const auto crasher = *find_process(status, "crasher");
  EXPECT_GE(crasher["restarts"].get<int>(), 5);
  EXPECT_EQ(crasher["last_exit"], "exit code 1");

  // `fastdds shm clean` ran before restarts (at least one call per restart seen so far).
  const auto calls = read_file(shm_log_);
  EXPECT_GE(std::count(calls.begin(), calls.end(), '\n'), 6) << calls;
  EXPECT_EQ(calls.substr(0, calls.find('\n')), "shm clean");

  // SIGTERM: everything stops, the supervisor exits 0 within stop_timeout + 1 s.
  const auto term_at = Clock::now();
  ASSERT_EQ(::kill(supervisor.pid(), SIGTERM), 0);
  EXPECT_EQ(supervisor.exit_code(5s), 0) << supervisor.stderr_text();
  EXPECT_LT(ms_since(term_at), 1500.0 + 1000.0);
  expect_nothing_left(all_pids);

  const auto final_status = read_status(status_file_);
  ASSERT_TRUE(final_status);
  EXPECT_EQ((*final_status)["supervisor_state"], "exited");
  for (const auto& p : (*final_status)["processes"]) {
    EXPECT_EQ(p["state"], "stopped") << p.dump();
    EXPECT_EQ(p["pid"], 0);
  }
  const auto log = supervisor.stderr_text();
  EXPECT_NE(
      log.find("sleeper (pid " + std::to_string(sleeper_pid) + ") exited: signal 9 (SIGKILL)"),
      std::string::npos)
      << log;
  EXPECT_NE(log.find("crasher restarted"), std::string::npos);
}

TEST_F(SupervisorTest, SigtermEscalatesToSigkillAfterTheStopTimeout) {
  // This child ignores SIGTERM (and so do the sleeps it runs, by inheritance).
  const auto launch = write_launch(R"({
    "processes": [
      {"name": "stubborn", "executable": "sh",
       "args": ["-c", "trap '' TERM; while :; do sleep 0.05; done"]},
      {"name": "polite", "executable": "sleep", "args": ["1000"]}],
    "stop_timeout_ms": 1000})");
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());
  std::set<pid_t> pids;
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = read_status(status_file_);
        if (!s) return false;
        for (const auto& p : (*s)["processes"]) {
          if (p["state"] != "running") return false;
        }
        for (const auto& p : (*s)["processes"]) pids.insert(p["pid"].get<pid_t>());
        return true;
      },
      3s));
  std::this_thread::sleep_for(100ms);  // let the trap be installed

  const auto term_at = Clock::now();
  ASSERT_EQ(::kill(supervisor.pid(), SIGTERM), 0);
  EXPECT_EQ(supervisor.exit_code(5s), 0);
  const double took = ms_since(term_at);
  EXPECT_GE(took, 1000.0);           // waited the full stop timeout for "stubborn"
  EXPECT_LT(took, 1000.0 + 1000.0);  // then killed it at once
  expect_nothing_left(pids);
  const auto log = supervisor.stderr_text();
  EXPECT_NE(log.find("stubborn (pid"), std::string::npos);
  EXPECT_NE(log.find("did not stop within 1000 ms: SIGKILL"), std::string::npos) << log;
  const auto final_status = read_status(status_file_);
  ASSERT_TRUE(final_status);
  EXPECT_EQ((*find_process(*final_status, "stubborn"))["last_exit"], "signal 9 (SIGKILL)");
  EXPECT_EQ((*find_process(*final_status, "polite"))["last_exit"], "signal 15 (SIGTERM)");
}

TEST_F(SupervisorTest, ChildrenDieWithASupervisorKilledOutright) {
  const auto launch = write_launch(R"({"processes": [
      {"name": "a", "executable": "sleep", "args": ["1000"]},
      {"name": "b", "executable": "sleep", "args": ["1001"]}]})");
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());
  std::set<pid_t> pids;
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = read_status(status_file_);
        if (!s) return false;
        pids.clear();
        for (const auto& p : (*s)["processes"]) {
          if (p["state"] != "running") return false;
          pids.insert(p["pid"].get<pid_t>());
        }
        return true;
      },
      3s));
  ASSERT_EQ(::kill(supervisor.pid(), SIGKILL), 0);
  ASSERT_TRUE(supervisor.wait_exit(2s));
  // Re-parented to us (subreaper), each child must have received its parent-death
  // signal: reap them and check how they died.
  for (const pid_t pid : pids) {
    int status = 0;
    pid_t reaped = 0;
    ASSERT_TRUE(wait_until([&] { return (reaped = ::waitpid(pid, &status, WNOHANG)) == pid; }, 2s))
        << "pid " << pid << " survived its supervisor";
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << "pid " << pid;
  }
  expect_nothing_left(pids);
}

TEST_F(SupervisorTest, AnOrphanThatLeftItsProcessGroupIsKilledAtExit) {
  // The child starts a sleep in a session of its own (out of reach of the group kill)
  // and exits once that sleep has left its group (0.3 s is ample); the sleep is
  // re-parented to the supervisor, a subreaper.
  const auto orphan_pid_file = dir_.path() / "orphan.pid";
  const auto launch = write_launch(R"({"processes": [
      {"name": "daemoniser", "executable": "sh",
       "args": ["-c", "setsid sleep 1000 & echo $! > )" +
                                   orphan_pid_file.string() + R"(; sleep 0.3"],
       "restart": "never"}]})");
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());
  // The only process ended cleanly: the supervisor exits 0, killing the orphan first.
  EXPECT_EQ(supervisor.exit_code(5s), 0) << supervisor.stderr_text();
  const pid_t orphan = std::stoi(read_file(orphan_pid_file));
  EXPECT_NE(supervisor.stderr_text().find("adopted orphan pid " + std::to_string(orphan) +
                                          " still running at exit: SIGKILL"),
            std::string::npos)
      << supervisor.stderr_text();
  expect_nothing_left({orphan});
}

TEST_F(SupervisorTest, ChildOutputGoesToStderrPrefixedWithItsName) {
  const auto launch = write_launch(R"({"processes": [
      {"name": "talker", "executable": "sh",
       "args": ["-c", "echo hello from talker; echo to stderr >&2; printf 'no newline'"],
       "restart": "never"}]})");
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());
  // Every process ended for good with exit 0: the supervisor exits 0 by itself.
  EXPECT_EQ(supervisor.exit_code(5s), 0);
  const auto log = supervisor.stderr_text();
  EXPECT_NE(log.find("\n[talker] hello from talker\n"), std::string::npos) << log;
  EXPECT_NE(log.find("\n[talker] to stderr\n"), std::string::npos) << log;
  EXPECT_NE(log.find("\n[talker] no newline\n"), std::string::npos) << log;
  const auto status = read_status(status_file_);
  ASSERT_TRUE(status);
  EXPECT_EQ((*find_process(*status, "talker"))["state"], "stopped");
  EXPECT_EQ((*find_process(*status, "talker"))["last_exit"], "exit code 0");
}

// Each run's CPU time, from wait4(2), in the status file and the exit's log line: a
// shell loop that counts to 200 000 spends a tenth of a second or more; a sleep nearly none.
TEST_F(SupervisorTest, StatusAndLogGiveTheCpuTimeOfEachRun) {
  const auto launch = write_launch(R"({"processes": [
      {"name": "busy", "executable": "sh",
       "args": ["-c", "i=0; while [ $i -lt 200000 ]; do i=$((i+1)); done"], "restart": "never"},
      {"name": "idle", "executable": "sh", "args": ["-c", "sleep 0.3"], "restart": "never"}]})");
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());
  EXPECT_EQ(supervisor.exit_code(30s), 0);
  const auto status = read_status(status_file_);
  ASSERT_TRUE(status);
  const auto& busy = *find_process(*status, "busy");
  const auto& idle = *find_process(*status, "idle");
  const double busy_cpu = busy["last_cpu_user_s"].get<double>() + busy["last_cpu_system_s"].get<double>();
  const double idle_cpu = idle["last_cpu_user_s"].get<double>() + idle["last_cpu_system_s"].get<double>();
  EXPECT_GT(busy_cpu, 0.1);
  EXPECT_LT(busy_cpu, 30.0);
  EXPECT_LT(idle_cpu, 0.05);
  const auto log = supervisor.stderr_text();
  EXPECT_NE(log.find("busy (pid "), std::string::npos) << log;
  EXPECT_NE(log.find("s user + "), std::string::npos) << log;
}

TEST_F(SupervisorTest, LogDirGetsOneFilePerProcessAcrossRestarts) {
  const auto launch = write_launch(R"({"processes": [
      {"name": "flaky", "executable": "sh", "args": ["-c", "echo run; exit 3"],
       "restart": "on-failure"},
      {"name": "never", "executable": "sh", "args": ["-c", "echo once; exit 4"],
       "restart": "never"}],
    "restart_backoff_ms": {"initial": 50, "max": 50, "reset_after_ms": 10000}})");
  auto args = args_for(launch);
  const auto log_dir = dir_.path() / "logs" / "nested";
  args.insert(args.end(), {"--log-dir", log_dir.string()});
  SupervisorProcess supervisor(args, env_with_stub_fastdds(), dir_.path());
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = read_status(status_file_);
        return s && (*find_process(*s, "flaky"))["restarts"].get<int>() >= 2 &&
               (*find_process(*s, "never"))["state"] == "failed";
      },
      5s))
      << supervisor.stderr_text();
  ::kill(supervisor.pid(), SIGTERM);
  EXPECT_EQ(supervisor.exit_code(5s), 0);
  const auto flaky = read_file(log_dir / "flaky.log");
  EXPECT_GE(std::count(flaky.begin(), flaky.end(), '\n'), 5) << flaky;  // 3 banners, 2+ runs
  EXPECT_NE(flaky.find("restart 2 of flaky"), std::string::npos) << flaky;
  EXPECT_NE(read_file(log_dir / "never.log").find("once\n"), std::string::npos);
  EXPECT_EQ(supervisor.stderr_text().find("[flaky] run"), std::string::npos);
  const auto status = read_status(status_file_);
  EXPECT_EQ((*find_process(*status, "never"))["last_exit"], "exit code 4");
}

TEST_F(SupervisorTest, ExitsOneWhenEveryProcessEndedAndOneFailed) {
  const auto launch = write_launch(R"({"processes": [
      {"name": "ok", "executable": "true", "restart": "never"},
      {"name": "bad", "executable": "false", "restart": "never"}]})");
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());
  EXPECT_EQ(supervisor.exit_code(5s), 1);
  const auto status = read_status(status_file_);
  ASSERT_TRUE(status);
  EXPECT_EQ((*find_process(*status, "ok"))["state"], "stopped");
  EXPECT_EQ((*find_process(*status, "bad"))["state"], "failed");
}

TEST_F(SupervisorTest, AlwaysRestartsEvenAfterACleanExit) {
  const auto launch = write_launch(R"({"processes": [
      {"name": "oneshot", "executable": "true", "restart": "always"},
      {"name": "failer", "executable": "false", "restart": "on-failure"},
      {"name": "clean-exit", "executable": "true", "restart": "on-failure"}],
    "restart_backoff_ms": {"initial": 20, "max": 40, "reset_after_ms": 10000}})");
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = read_status(status_file_);
        return s && (*find_process(*s, "oneshot"))["restarts"].get<int>() >= 3 &&
               (*find_process(*s, "failer"))["restarts"].get<int>() >= 3;
      },
      5s))
      << supervisor.stderr_text();
  const auto status = read_status(status_file_);
  EXPECT_EQ((*find_process(*status, "clean-exit"))["state"], "stopped");  // exit 0: not restarted
  EXPECT_EQ((*find_process(*status, "clean-exit"))["restarts"], 0);
  ::kill(supervisor.pid(), SIGINT);
  EXPECT_EQ(supervisor.exit_code(5s), 0);
}

TEST_F(SupervisorTest, EnvironmentPlaceholdersAndStartOrderReachTheChildren) {
  const auto out = dir_.path() / "env.txt";
  const auto order = dir_.path() / "order.txt";
  write_file(
      bin_ / "dump-env.sh",
      "#!/bin/sh\n"
      "echo \"$AVF_DOMAIN_ID|$FASTDDS_DEFAULT_PROFILES_FILE|$ONLY_ME|${NOTIFY_SOCKET-unset}|$1\""
      " > '" +
          out.string() +
          "'\n"
          "echo second >> '" +
          order.string() + "'\n",
      true);
  const auto launch = write_launch(R"({
    "processes": [
      {"name": "first", "executable": "sh", "args": ["-c", "echo first >> )" +
                                   order.string() + R"("],
       "restart": "never"},
      {"name": "dumper", "executable": "{bin_dir}/dump-env.sh", "args": ["{config_dir}/x.json"],
       "env": {"ONLY_ME": "yes"}, "restart": "never", "start_delay_ms": 300}],
    "environment": {"FASTDDS_DEFAULT_PROFILES_FILE": "{config_dir}/qos/avf_qos.xml"}})");
  auto env = env_with_stub_fastdds();
  env["AVF_DOMAIN_ID"] = "42";
  env["NOTIFY_SOCKET"] = "/run/systemd/notify";  // the supervisor's own, never the children's
  const auto started = Clock::now();
  SupervisorProcess supervisor(args_for(launch), env, dir_.path());
  EXPECT_EQ(supervisor.exit_code(5s), 0) << supervisor.stderr_text();
  EXPECT_GE(ms_since(started), 300.0);  // start_delay_ms of the second process
  EXPECT_EQ(read_file(out), "42|" + config_.string() + "/qos/avf_qos.xml|yes|unset|" +
                                config_.string() + "/x.json\n");
  EXPECT_EQ(read_file(order), "first\nsecond\n");
}

TEST_F(SupervisorTest, RestartsWhenShmCleanFailsOrFastddsIsAbsent) {
  // A failing fastdds: the restart goes on, with a warning.
  write_file(bin_ / "fastdds", "#!/bin/sh\nexit 1\n", true);
  const auto launch = write_launch(R"({"processes": [
      {"name": "sleeper", "executable": "/bin/sleep", "args": ["1000"]}],
    "restart_backoff_ms": {"initial": 50, "max": 100, "reset_after_ms": 10000}})");
  for (const bool with_fastdds : {true, false}) {
    SCOPED_TRACE(with_fastdds ? "failing fastdds" : "no fastdds on PATH");
    fs::remove(status_file_);
    // Without fastdds: PATH holds only an empty directory; the executable is absolute.
    const auto empty = dir_.path() / "empty";
    fs::create_directories(empty);
    const std::map<std::string, std::string> env{
        {"PATH", with_fastdds ? bin_.string() : empty.string()}};
    SupervisorProcess supervisor(args_for(launch), env, dir_.path());
    pid_t first = 0;
    ASSERT_TRUE(wait_until(
        [&] {
          const auto s = read_status(status_file_);
          if (!s || (*s)["processes"][0]["state"] != "running") return false;
          first = (*s)["processes"][0]["pid"];
          return true;
        },
        3s));
    ::kill(first, SIGKILL);
    ASSERT_TRUE(wait_until(
        [&] {
          const auto s = read_status(status_file_);
          return s && (*s)["processes"][0]["restarts"] == 1 &&
                 (*s)["processes"][0]["state"] == "running";
        },
        3s))
        << supervisor.stderr_text();
    ::kill(supervisor.pid(), SIGTERM);
    EXPECT_EQ(supervisor.exit_code(5s), 0);
    const auto log = supervisor.stderr_text();
    EXPECT_NE(log.find(with_fastdds ? "fastdds shm clean failed" : "fastdds is not on PATH"),
              std::string::npos)
        << log;
  }
}

// Bad launch files: exit code 2, a message naming the problem, and nothing started.
struct BadLaunch {
  const char* label;
  std::string text;
  std::vector<std::string> expected;  // each must appear in stderr
};

// gtest prints a parameter's bytes unless told otherwise.
void PrintTo(const BadLaunch& launch, std::ostream* out) { *out << launch.label; }

class BadLaunchFileTest : public SupervisorTest, public ::testing::WithParamInterface<BadLaunch> {};

TEST_P(BadLaunchFileTest, ExitsTwoNamingTheProblemBeforeStartingAnything) {
  const auto marker = dir_.path() / "started";
  // The first process would leave a marker if anything were started.
  std::string text = GetParam().text;
  const std::string toucher =
      R"({"name": "toucher", "executable": "touch", "args": [")" + marker.string() + R"("]})";
  const auto at = text.find("TOUCHER");
  if (at != std::string::npos) text.replace(at, 7, toucher);
  const auto launch = write_launch(text);
  SupervisorProcess supervisor(args_for(launch), env_with_stub_fastdds(), dir_.path());
  EXPECT_EQ(supervisor.exit_code(5s), 2);
  const auto log = supervisor.stderr_text();
  for (const auto& part : GetParam().expected) {
    EXPECT_NE(log.find(part), std::string::npos) << "missing '" << part << "' in:\n" << log;
  }
  EXPECT_FALSE(fs::exists(marker));
  EXPECT_FALSE(fs::exists(status_file_));
}

INSTANTIATE_TEST_SUITE_P(
    Deploy, BadLaunchFileTest,
    ::testing::Values(
        BadLaunch{"MalformedJson",
                  R"({"processes": [TOUCHER,]})",
                  {"invalid launch file", "malformed JSON", "line 1"}},
        BadLaunch{"UnknownKey",
                  R"({"processes": [TOUCHER], "stop_timout_ms": 100})",
                  {"stop_timout_ms: unknown key"}},
        BadLaunch{"UnknownProcessKey",
                  R"({"processes": [TOUCHER, {"name": "x", "executable": "sleep", "argz": []}]})",
                  {"processes[1].argz: unknown key"}},
        BadLaunch{
            "MissingExecutable",
            R"({"processes": [TOUCHER, {"name": "ghost", "executable": "avf-no-such-service"}]})",
            {"processes[1].executable", "\"avf-no-such-service\"", "not found"}},
        BadLaunch{"DuplicateName",
                  R"({"processes": [TOUCHER, {"name": "toucher", "executable": "sleep"}]})",
                  {"processes[1].name: duplicate name \"toucher\""}},
        BadLaunch{"WrongType",
                  R"({"processes": [TOUCHER], "restart_backoff_ms": {"initial": "fast"}})",
                  {"restart_backoff_ms.initial: expected an integer"}}),
    [](const ::testing::TestParamInfo<BadLaunch>& param_info) {
      return std::string(param_info.param.label);
    });

TEST_F(SupervisorTest, BadCommandLineExitsTwo) {
  {
    SupervisorProcess supervisor({}, {}, dir_.path());
    EXPECT_EQ(supervisor.exit_code(5s), 2);
    EXPECT_NE(supervisor.stderr_text().find("--launch FILE is required"), std::string::npos);
  }
  {
    SupervisorProcess supervisor({"--launch", "x.json", "--bin-dir", "/nonexistent"}, {},
                                 dir_.path());
    EXPECT_EQ(supervisor.exit_code(5s), 2);
    EXPECT_NE(supervisor.stderr_text().find("--bin-dir /nonexistent: not a directory"),
              std::string::npos);
  }
  {
    SupervisorProcess supervisor({"--lunch", "x.json"}, {}, dir_.path());
    EXPECT_EQ(supervisor.exit_code(5s), 2);
    EXPECT_NE(supervisor.stderr_text().find("unknown argument '--lunch'"), std::string::npos);
  }
}

// The shipped launch files validate against a bin dir holding every service binary
// (stand-ins here) and the source tree's configs/.
TEST_F(SupervisorTest, ShippedLaunchFilesPassCheck) {
  for (const char* svc : {"robot-driver", "fixture-controller", "path-server", "myo-bridge",
                          "intent-estimator", "experiment-logger", "sim-operator"}) {
    write_file(bin_ / (std::string("avf-") + svc), "#!/bin/sh\n", true);
  }
  const fs::path configs = fs::path(AVF_SOURCE_DIR) / "configs";
  struct Shipped {
    const char* file;
    int count;
    const char* driver_config;
  };
  for (const auto& [file, count, driver_config] :
       {Shipped{"sim.json", 7, "/robot-driver.json"}, Shipped{"sim-lockstep.json", 7, "/sim/robot-driver.json"},
        Shipped{"lab.json", 6, "/robot-driver.json"}}) {
    SupervisorProcess supervisor({"--check", "--launch", (configs / "launch" / file).string(),
                                  "--bin-dir", bin_.string(), "--config-dir", configs.string()},
                                 {}, dir_.path());
    EXPECT_EQ(supervisor.exit_code(5s), 0) << supervisor.stderr_text();
    const auto out = supervisor.stdout_text();
    EXPECT_NE(out.find(std::to_string(count) + " processes"), std::string::npos) << out;
    EXPECT_NE(out.find((bin_ / "avf-robot-driver").string() + " --config " +
                       fs::absolute(configs).lexically_normal().string() + driver_config),
              std::string::npos)
        << out;
    EXPECT_EQ(out.find("avf-sim-operator") != std::string::npos, count == 7) << out;
  }
}

}  // namespace
