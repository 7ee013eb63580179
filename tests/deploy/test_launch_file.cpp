// Launch-file parsing and validation (deploy/supervisor/launch_file.hpp).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "launch_file.hpp"

#ifndef AVF_SOURCE_DIR
#error "AVF_SOURCE_DIR must point at the source tree (for configs/launch)"
#endif

namespace avf::supervisor {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const LaunchContext kContext{"/etc/avf-test", "/opt/avf/bin", "/usr/bin:/bin"};

std::string joined(const std::vector<std::string>& problems) {
  std::string out;
  for (const auto& p : problems) out += p + "\n";
  return out;
}

// True if some problem contains every one of `parts`.
bool has_problem(const LaunchResult& result, std::initializer_list<std::string_view> parts) {
  return std::any_of(result.problems.begin(), result.problems.end(), [&](const std::string& p) {
    return std::all_of(parts.begin(), parts.end(),
                       [&](std::string_view part) { return p.find(part) != std::string::npos; });
  });
}

TEST(LaunchFile, MinimalFileGetsTheDocumentedDefaults) {
  const auto result =
      parse_launch_text(R"({"processes": [{"name": "a", "executable": "x"}]})", kContext);
  ASSERT_TRUE(result.spec) << joined(result.problems);
  const auto& spec = *result.spec;
  ASSERT_EQ(spec.processes.size(), 1u);
  EXPECT_EQ(spec.processes[0].restart, RestartPolicy::kOnFailure);
  EXPECT_EQ(spec.processes[0].start_delay, 0ms);
  EXPECT_TRUE(spec.processes[0].args.empty());
  EXPECT_TRUE(spec.processes[0].env.empty());
  EXPECT_EQ(spec.restart_backoff.initial, 200ms);
  EXPECT_EQ(spec.restart_backoff.max, 5000ms);
  EXPECT_EQ(spec.restart_backoff.reset_after, 10000ms);
  EXPECT_EQ(spec.stop_timeout, 3000ms);
  EXPECT_TRUE(spec.environment.empty());
  EXPECT_TRUE(spec.fastdds_shm_clean);
}

TEST(LaunchFile, EveryKeyIsReadAndPlaceholdersAreSubstituted) {
  const auto result = parse_launch_text(R"({
    "processes": [
      {"name": "robot-driver", "executable": "{bin_dir}/avf-robot-driver",
       "args": ["--config", "{config_dir}/robot-driver.json", "{not a placeholder}"],
       "env": {"K": "V", "WHERE": "{config_dir}"}, "restart": "always", "start_delay_ms": 250},
      {"name": "b", "executable": "y", "restart": "never"}
    ],
    "restart_backoff_ms": {"initial": 100, "max": 800, "reset_after_ms": 2000},
    "stop_timeout_ms": 1500,
    "environment": {"FASTDDS_DEFAULT_PROFILES_FILE": "{config_dir}/qos/avf_qos.xml"},
    "fastdds_shm_clean": false})",
                                        kContext);
  ASSERT_TRUE(result.spec) << joined(result.problems);
  const auto& spec = *result.spec;
  ASSERT_EQ(spec.processes.size(), 2u);
  const auto& driver = spec.processes[0];
  EXPECT_EQ(driver.name, "robot-driver");
  EXPECT_EQ(driver.executable, "/opt/avf/bin/avf-robot-driver");
  EXPECT_EQ(driver.args, (std::vector<std::string>{"--config", "/etc/avf-test/robot-driver.json",
                                                   "{not a placeholder}"}));
  EXPECT_EQ(driver.env.at("K"), "V");
  EXPECT_EQ(driver.env.at("WHERE"), "/etc/avf-test");
  EXPECT_EQ(driver.restart, RestartPolicy::kAlways);
  EXPECT_EQ(driver.start_delay, 250ms);
  EXPECT_EQ(spec.processes[1].restart, RestartPolicy::kNever);
  EXPECT_EQ(spec.restart_backoff.initial, 100ms);
  EXPECT_EQ(spec.restart_backoff.max, 800ms);
  EXPECT_EQ(spec.restart_backoff.reset_after, 2000ms);
  EXPECT_EQ(spec.stop_timeout, 1500ms);
  EXPECT_EQ(spec.environment.at("FASTDDS_DEFAULT_PROFILES_FILE"), "/etc/avf-test/qos/avf_qos.xml");
  EXPECT_FALSE(spec.fastdds_shm_clean);
}

TEST(LaunchFile, MalformedJsonIsReportedWithItsPosition) {
  const auto result = parse_launch_text("{\"processes\": [\n  {\"name\": \"a\",}\n]}", kContext);
  EXPECT_FALSE(result.spec);
  EXPECT_TRUE(has_problem(result, {"malformed JSON", "line 2"})) << joined(result.problems);
}

TEST(LaunchFile, UnknownKeysAreNamedWithTheirPath) {
  const auto result = parse_launch_text(R"({
    "processes": [{"name": "a", "executable": "x", "restat": "always"}],
    "stop_timeout": 5,
    "restart_backoff_ms": {"inital": 100}})",
                                        kContext);
  EXPECT_FALSE(result.spec);
  EXPECT_TRUE(has_problem(result, {"processes[0].restat", "unknown key"}))
      << joined(result.problems);
  EXPECT_TRUE(has_problem(result, {"stop_timeout", "unknown key"}));
  EXPECT_TRUE(has_problem(result, {"restart_backoff_ms.inital", "unknown key"}));
}

TEST(LaunchFile, WrongTypesAreNamedWithTheirPath) {
  const auto result = parse_launch_text(R"({
    "processes": [{"name": "a", "executable": "x", "args": "--config",
                   "env": {"AVF_DOMAIN_ID": 3}, "restart": "sometimes",
                   "start_delay_ms": "10"},
                  {"name": 7, "executable": ["x"], "args": [1]}],
    "stop_timeout_ms": 2.5,
    "fastdds_shm_clean": "yes"})",
                                        kContext);
  EXPECT_FALSE(result.spec);
  EXPECT_TRUE(has_problem(result, {"processes[0].args", "expected an array"}))
      << joined(result.problems);
  EXPECT_TRUE(has_problem(result, {"processes[0].env.AVF_DOMAIN_ID", "expected a string"}));
  EXPECT_TRUE(has_problem(result, {"processes[0].restart", "\"sometimes\""}));
  EXPECT_TRUE(has_problem(result, {"processes[0].start_delay_ms", "integer"}));
  EXPECT_TRUE(has_problem(result, {"processes[1].name", "expected a string"}));
  EXPECT_TRUE(has_problem(result, {"processes[1].executable", "expected a string"}));
  EXPECT_TRUE(has_problem(result, {"processes[1].args[0]", "expected a string"}));
  EXPECT_TRUE(has_problem(result, {"stop_timeout_ms", "integer"}));
  EXPECT_TRUE(has_problem(result, {"fastdds_shm_clean", "true or false"}));
}

TEST(LaunchFile, MissingRequiredKeysAreReported) {
  EXPECT_TRUE(has_problem(parse_launch_text("{}", kContext), {"processes", "missing"}));
  EXPECT_TRUE(
      has_problem(parse_launch_text(R"({"processes": []})", kContext), {"processes", "empty"}));
  const auto result = parse_launch_text(R"({"processes": [{"args": []}]})", kContext);
  EXPECT_TRUE(has_problem(result, {"processes[0].name", "missing"}));
  EXPECT_TRUE(has_problem(result, {"processes[0].executable", "missing"}));
  EXPECT_TRUE(has_problem(parse_launch_text("[1, 2]", kContext), {"JSON object"}));
}

TEST(LaunchFile, DuplicateNamesPointAtBothEntries) {
  const auto result = parse_launch_text(R"({"processes": [
    {"name": "a", "executable": "x"}, {"name": "b", "executable": "x"},
    {"name": "a", "executable": "y"}]})",
                                        kContext);
  EXPECT_FALSE(result.spec);
  EXPECT_TRUE(has_problem(result, {"processes[2].name", "duplicate name \"a\"", "processes[0]"}))
      << joined(result.problems);
}

TEST(LaunchFile, RangesAndNamesAreChecked) {
  const auto result = parse_launch_text(R"({"processes": [
    {"name": "../evil", "executable": "x", "start_delay_ms": -1}],
    "restart_backoff_ms": {"initial": 900, "max": 800, "reset_after_ms": 0},
    "stop_timeout_ms": 99999999})",
                                        kContext);
  EXPECT_FALSE(result.spec);
  EXPECT_TRUE(has_problem(result, {"processes[0].name", "not a valid name"}))
      << joined(result.problems);
  EXPECT_TRUE(has_problem(result, {"processes[0].start_delay_ms", "got -1"}));
  EXPECT_TRUE(
      has_problem(result, {"restart_backoff_ms", "initial (900 ms) must not exceed max (800 ms)"}));
  EXPECT_TRUE(has_problem(result, {"restart_backoff_ms.reset_after_ms", "got 0"}));
  EXPECT_TRUE(has_problem(result, {"stop_timeout_ms", "got 99999999"}));
}

TEST(LaunchFile, MisspeltPlaceholderIsReported) {
  const auto result = parse_launch_text(
      R"({"processes": [{"name": "a", "executable": "x", "args": ["{confg_dir}/a.json"]}]})",
      kContext);
  EXPECT_TRUE(has_problem(result, {"processes[0].args[0]", "unknown placeholder {confg_dir}"}))
      << joined(result.problems);
}

TEST(LaunchFile, EveryProblemIsReportedInOneRun) {
  const auto result = parse_launch_text(R"({"processes": [{"name": "a", "executable": "x",
    "restart": "no"}], "stop_timeout_ms": "1", "extra": 1})",
                                        kContext);
  EXPECT_EQ(result.problems.size(), 3u) << joined(result.problems);
}

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "avf-launch-test-XXXXXX").string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void write_file(const fs::path& path, const std::string& content, fs::perms perms) {
  std::ofstream(path) << content;
  fs::permissions(path, perms);
}

TEST(FindExecutable, BinDirComesBeforePathAndNonExecutablesAreSkipped) {
  TempDir bin, path1, path2;
  const auto exe = fs::perms::owner_all;
  write_file(bin.path() / "tool", "#!/bin/sh\n", exe);
  write_file(path1.path() / "tool", "#!/bin/sh\n", exe);
  write_file(path1.path() / "other", "#!/bin/sh\n", fs::perms::owner_read);  // not executable
  write_file(path2.path() / "other", "#!/bin/sh\n", exe);
  fs::create_directory(path1.path() / "dir");  // a directory is never an executable

  const std::string path_env = path1.path().string() + ":" + path2.path().string();
  EXPECT_EQ(find_executable("tool", bin.path().string(), path_env), bin.path() / "tool");
  EXPECT_EQ(find_executable("tool", "", path_env), path1.path() / "tool");
  EXPECT_EQ(find_executable("other", bin.path().string(), path_env), path2.path() / "other");
  EXPECT_EQ(find_executable("dir", "", path_env), std::nullopt);
  EXPECT_EQ(find_executable("missing", bin.path().string(), path_env), std::nullopt);
  EXPECT_EQ(find_executable((bin.path() / "tool").string(), "", ""), bin.path() / "tool");
  EXPECT_EQ(find_executable((path1.path() / "other").string(), "", ""), std::nullopt);
}

// Found by fuzz_launch_file (tests/fuzz): a JSON "\u0000" inside a string reached the
// spec, and execve would have cut the argument, executable or variable there.
TEST(LaunchFile, ANulCharacterInAStringIsAProblemNamingItsKey) {
  const auto result = parse_launch_text(R"({
    "processes": [{"name": "a", "executable": "x\u0000y", "args": ["--config", "c\u0000.json"],
                   "env": {"A": "1\u0000"}}],
    "environment": {"B": "\u0000"}})",
                                        kContext);
  EXPECT_FALSE(result.spec);
  EXPECT_TRUE(has_problem(result, {"processes[0].executable", "NUL"})) << joined(result.problems);
  EXPECT_TRUE(has_problem(result, {"processes[0].args[1]", "NUL"})) << joined(result.problems);
  EXPECT_TRUE(has_problem(result, {"processes[0].env.A", "NUL"})) << joined(result.problems);
  EXPECT_TRUE(has_problem(result, {"environment.B", "NUL"})) << joined(result.problems);
}

// Found by fuzz_launch_file: a number beyond the range of a double made nlohmann's parser
// throw out_of_range (not parse_error), which escaped parse_launch_text and would have
// ended avf-supervisor with std::terminate instead of a problem.
TEST(LaunchFile, ANumberBeyondTheRangeOfADoubleIsMalformedJson) {
  LaunchResult result;
  ASSERT_NO_THROW(result = parse_launch_text(
                      R"({"processes": [{"name": "a", "executable": "x"}], "stop_timeout_ms": 1e400})",
                      kContext));
  EXPECT_FALSE(result.spec);
  EXPECT_TRUE(has_problem(result, {"malformed JSON", "number overflow"})) << joined(result.problems);
}

// Found by fuzz_launch_file with AVF_FUZZ_STRICT_MESSAGES=1: nlohmann's parse error quotes
// the last bytes read, raw (here a stray 0xEF): a problem never carries raw input bytes.
TEST(LaunchFile, AMalformedFileIsReportedInPrintableText) {
  const auto result = parse_launch_text("\xef\x01{}", kContext);
  ASSERT_EQ(result.problems.size(), 1u);
  const std::string& p = result.problems[0];
  EXPECT_NE(p.find("malformed JSON"), std::string::npos) << p;
  for (unsigned char c : p) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "byte " << int(c) << " in " << p;
}

// Found by fuzz_launch_file with AVF_FUZZ_STRICT_MESSAGES=1: an unknown key was quoted as
// the file has it (here a NUL and a U+00FF).
TEST(LaunchFile, AnUnknownKeyIsQuotedEscaped) {
  const auto result = parse_launch_text(
      R"({"processes": [{"name": "a", "executable": "b", "re\u0000st\u00ff": 1}]})", kContext);
  EXPECT_TRUE(has_problem(result, {"processes[0].re\\x00st\\xc3\\xbf: unknown key"})) << joined(result.problems);
  for (const std::string& p : result.problems) {
    for (unsigned char c : p) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "byte " << int(c) << " in " << p;
  }
}

TEST(LoadLaunchFile, MissingExecutableNamesTheProcessAndWhereItLooked) {
  TempDir dir;
  const auto file = dir.path() / "launch.json";
  std::ofstream(file) << R"({"processes": [{"name": "ok", "executable": "sh"},
                                           {"name": "ghost", "executable": "avf-no-such-binary"}]})";
  const auto result = load_launch_file(file, {"", dir.path().string(), "/usr/bin:/bin"});
  EXPECT_FALSE(result.spec);
  ASSERT_EQ(result.problems.size(), 1u);
  EXPECT_TRUE(
      has_problem(result, {file.string(), "processes[1].executable", "\"avf-no-such-binary\"",
                           "\"ghost\"", "not found", dir.path().string()}))
      << joined(result.problems);
}

TEST(LoadLaunchFile, ParseProblemsAndMissingExecutablesComeTogether) {
  TempDir dir;
  const auto file = dir.path() / "launch.json";
  std::ofstream(file) << R"({"processes": [{"name": "ghost", "executable": "avf-no-such-binary",
                                            "restart": "sometimes"}]})";
  const auto result = load_launch_file(file, {"", "", "/usr/bin:/bin"});
  EXPECT_EQ(result.problems.size(), 2u) << joined(result.problems);
}

TEST(LoadLaunchFile, UnreadableFileIsReported) {
  const auto result = load_launch_file("/nonexistent/launch.json", kContext);
  EXPECT_FALSE(result.spec);
  EXPECT_TRUE(has_problem(result, {"/nonexistent/launch.json", "cannot open"}));
}

// The shipped launch files: sim runs all seven services, lab the same without the
// simulated operator, each with its own configs/<service>.json.
std::vector<std::string> names_of(const LaunchSpec& spec) {
  std::vector<std::string> names;
  for (const auto& p : spec.processes) names.push_back(p.name);
  return names;
}

LaunchSpec parse_shipped(const std::string& name) {
  std::ifstream in(fs::path(AVF_SOURCE_DIR) / "configs" / "launch" / name);
  // Through rdbuf(), not istreambuf_iterator: GCC 12 -O2 -Wnull-dereference warns about the latter.
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  EXPECT_FALSE(text.empty()) << name;
  auto result = parse_launch_text(text, kContext);
  EXPECT_TRUE(result.spec) << name << ":\n" << joined(result.problems);
  return result.spec.value_or(LaunchSpec{});
}

TEST(ShippedLaunchFiles, SimRunsAllSevenServicesWithTheirConfigs) {
  const auto sim = parse_shipped("sim.json");
  const std::set<std::string> expected{"robot-driver", "fixture-controller", "path-server",
                                       "myo-bridge",   "intent-estimator",   "experiment-logger",
                                       "sim-operator"};
  const auto names = names_of(sim);
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()), expected);
  EXPECT_EQ(names.size(), 7u);
  for (const auto& p : sim.processes) {
    EXPECT_EQ(p.executable, "avf-" + p.name);
    EXPECT_EQ(p.args, (std::vector<std::string>{"--config", "/etc/avf-test/" + p.name + ".json"}));
    EXPECT_EQ(p.restart, RestartPolicy::kOnFailure) << p.name;
  }
  EXPECT_EQ(sim.environment.at("FASTDDS_DEFAULT_PROFILES_FILE"), "/etc/avf-test/qos/avf_qos.xml");
}

TEST(ShippedLaunchFiles, LabIsSimWithoutTheSimulatedOperator) {
  const auto sim = parse_shipped("sim.json");
  const auto lab = parse_shipped("lab.json");
  auto expected = names_of(sim);
  expected.erase(std::remove(expected.begin(), expected.end(), "sim-operator"), expected.end());
  EXPECT_EQ(names_of(lab), expected);
  for (std::size_t i = 0; i < lab.processes.size(); ++i) {
    EXPECT_EQ(lab.processes[i].args, sim.processes[i].args);
    EXPECT_EQ(lab.processes[i].restart, sim.processes[i].restart);
  }
  EXPECT_EQ(lab.environment, sim.environment);
  EXPECT_EQ(lab.stop_timeout, sim.stop_timeout);
}

}  // namespace
}  // namespace avf::supervisor
