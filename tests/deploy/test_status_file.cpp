// Status file rendering and atomic replacement (deploy/supervisor/status_file.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "status_file.hpp"

namespace avf::supervisor {
namespace {

namespace fs = std::filesystem;

TEST(StatusFile, RendersEveryFieldOfEveryProcess) {
  const std::vector<ProcessStatus> processes{
      {"robot-driver", 1234, ProcessState::kRunning, 2, "signal 9 (SIGKILL)", 0},
      {"path-server", 0, ProcessState::kBackoff, 5, "exit code 1", 800},
      {"myo-bridge", 0, ProcessState::kPending, 0, "", 0}};
  const auto doc = nlohmann::json::parse(render_status(77, "running", processes));
  EXPECT_EQ(doc.at("supervisor_pid"), 77);
  EXPECT_EQ(doc.at("supervisor_state"), "running");
  ASSERT_EQ(doc.at("processes").size(), 3u);
  const auto& driver = doc["processes"][0];
  EXPECT_EQ(driver.at("name"), "robot-driver");
  EXPECT_EQ(driver.at("pid"), 1234);
  EXPECT_EQ(driver.at("state"), "running");
  EXPECT_EQ(driver.at("restarts"), 2);
  EXPECT_EQ(driver.at("last_exit"), "signal 9 (SIGKILL)");
  EXPECT_EQ(doc["processes"][1].at("state"), "backoff");
  EXPECT_EQ(doc["processes"][1].at("backoff_ms"), 800);
  EXPECT_EQ(doc["processes"][2].at("state"), "pending");
  EXPECT_EQ(to_string(ProcessState::kStopped), "stopped");
  EXPECT_EQ(to_string(ProcessState::kFailed), "failed");
}

TEST(StatusFile, ReplacesTheFileAndLeavesNoTemporary) {
  std::string pattern = (fs::temp_directory_path() / "avf-status-test-XXXXXX").string();
  const fs::path dir = ::mkdtemp(pattern.data());
  const auto file = dir / "status.json";
  EXPECT_EQ(write_file_atomically(file, "first\n"), "");
  EXPECT_EQ(write_file_atomically(file, "second\n"), "");
  std::ifstream in(file);
  std::ostringstream content;
  content << in.rdbuf();
  EXPECT_EQ(content.str(), "second\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(StatusFile, ReportsAFailureWithThePath) {
  const auto error = write_file_atomically("/nonexistent-dir/status.json", "x");
  EXPECT_NE(error.find("/nonexistent-dir/status.json.tmp"), std::string::npos) << error;
}

}  // namespace
}  // namespace avf::supervisor
