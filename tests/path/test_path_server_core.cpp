// PathServerCore: path-server's commands without DDS. Recording and fitting, every
// refusal as an outcome (never a throw), selection and its version, delete, import, the
// default task, the pedal, and what the Path topic and the index are built from.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <fstream>

#include "avf/path/path_server_core.hpp"

namespace avf::path {
namespace {

namespace fs = std::filesystem;
using Kind = LibraryCommand::Kind;

class PathServerCoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("avf_path_server_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    options_.library_dir = dir_;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Half a circle of radius 5 cm at 1 kHz, the tool axis along -z.
  static void record_arc(PathServerCore& core, std::uint64_t first_seq = 1, int n = 3000) {
    for (int k = 0; k < n; ++k) {
      const double th = M_PI * k / (n - 1);
      core.add_state(first_seq + static_cast<std::uint64_t>(k), k * 1e-3,
                     Eigen::Vector3d(0.05 * std::cos(th), 0.05 * std::sin(th), 0.0), Eigen::Vector3d(0, 0, -1));
    }
  }
  // The id a "recorded <id>: ..." message names.
  static std::string recorded_id(const std::string& message) {
    const auto colon = message.find(':');
    return message.substr(9, colon - 9);
  }

  fs::path dir_;
  PathServerOptions options_;
};

TEST_F(PathServerCoreTest, RecordsFitsAndStoresADemonstration) {
  PathServerCore core(options_);
  record_arc(core);  // not recording yet: ignored
  auto r = core.handle({Kind::kRecordStart, "arc"});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.message, "recording 'arc'");
  EXPECT_FALSE(r.active_changed);
  EXPECT_EQ(core.status(), "recording 'arc', 0 samples");
  EXPECT_TRUE(core.index().recording);
  EXPECT_TRUE(core.recording());
  record_arc(core);
  EXPECT_EQ(core.status(), "recording 'arc', 3000 samples");
  r = core.handle({Kind::kRecordStop, ""});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.message.rfind("recorded arc-", 0), 0u) << r.message;
  const auto index = core.index();
  EXPECT_FALSE(index.recording);
  ASSERT_EQ(index.entries.size(), 1u);
  EXPECT_EQ(index.entries[0].id, recorded_id(r.message));
  EXPECT_NEAR(index.entries[0].length, M_PI * 0.05, 2e-3);
  EXPECT_TRUE(index.entries[0].has_demonstration);
  EXPECT_EQ(core.status(), "no active path");  // recorded, not selected
}

TEST_F(PathServerCoreTest, RecordingRefusalsAreOutcomes) {
  PathServerCore core(options_);
  auto r = core.handle({Kind::kRecordStop, ""});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message, "not recording");
  ASSERT_TRUE(core.handle({Kind::kRecordStart, ""}).ok);
  r = core.handle({Kind::kRecordStart, "other"});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message, "already recording 'demonstration'");
  r = core.handle({Kind::kRecordStop, ""});  // nothing recorded: refused by the recorder
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.message.empty());
  EXPECT_FALSE(core.index().recording);  // idle after a refused stop
  EXPECT_FALSE(core.recording());
  EXPECT_TRUE(core.index().entries.empty());
}

TEST_F(PathServerCoreTest, SelectVersionsTheActivePath) {
  PathServerCore core(options_);
  auto r = core.handle({Kind::kSelect, "no-such-path"});
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.active_changed);
  ASSERT_TRUE(core.handle({Kind::kRecordStart, "arc"}).ok);
  record_arc(core);
  const auto id = recorded_id(core.handle({Kind::kRecordStop, ""}).message);
  r = core.handle({Kind::kSelect, id});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(r.active_changed);
  EXPECT_EQ(r.message, "selected " + id + " v1");
  EXPECT_EQ(core.status(), "active " + id + " v1");
  const auto a = core.active();
  EXPECT_EQ(a.id, id);
  EXPECT_EQ(a.version, 1u);
  EXPECT_EQ(a.name, "arc");
  ASSERT_TRUE(a.path);
  EXPECT_TRUE(a.error.empty());
  EXPECT_EQ(core.index().active_id, id);

  r = core.handle({Kind::kDelete, id});
  EXPECT_FALSE(r.ok) << "the active path cannot be deleted";
  r = core.handle({Kind::kSelect, ""});
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.active_changed);
  EXPECT_EQ(r.message, "no active path");
  EXPECT_EQ(core.active().version, 2u);
  EXPECT_FALSE(core.active().path);
  r = core.handle({Kind::kDelete, id});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.message, "deleted " + id);
  EXPECT_TRUE(core.index().entries.empty());
}

TEST_F(PathServerCoreTest, AnUnreadableActivePathIsReportedNotThrown) {
  PathServerCore core(options_);
  ASSERT_TRUE(core.handle({Kind::kRecordStart, "arc"}).ok);
  record_arc(core);
  const auto id = recorded_id(core.handle({Kind::kRecordStop, ""}).message);
  ASSERT_TRUE(core.handle({Kind::kSelect, id}).ok);
  std::ofstream(dir_ / (id + ".path.json")) << "{ not json";
  const auto a = core.active();
  EXPECT_EQ(a.id, id);
  EXPECT_FALSE(a.path);
  EXPECT_FALSE(a.error.empty());
}

TEST_F(PathServerCoreTest, ImportTakesTheFileContents) {
  PathServerCore core(options_);
  auto r = core.handle({Kind::kImport, "{ not json"});
  EXPECT_FALSE(r.ok);
  std::vector<DemoSample> demo;
  for (int k = 0; k < 2000; ++k) {
    demo.push_back({k * 1e-3, Eigen::Vector3d(k * 5e-5, 0, 0), Eigen::Vector3d(0, 0, -1)});
  }
  r = core.handle({Kind::kImport, Path::fit(demo, {}).to_json().dump()});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.message.rfind("imported ", 0), 0u);
  EXPECT_EQ(core.index().entries.size(), 1u);
}

// Issue 15: the import took at most 4 KiB (the command's string bound); a real path is
// hundreds of kilobytes. Up to kMaxPathFileBytes is imported, named from its metadata;
// beyond it, a refusal naming the bound. Names from a command are echoed escaped.
TEST_F(PathServerCoreTest, ImportTakesRealSizesAndNamesTheBound) {
  PathServerCore core(options_);
  std::vector<DemoSample> demo;
  for (int k = 0; k < 6000; ++k) {
    const double th = 1.8 * M_PI * k / 5999;
    demo.push_back({k * 1e-3, Eigen::Vector3d(0.05 * std::cos(th), 0.05 * std::sin(th), 0), Eigen::Vector3d(0, 0, -1)});
  }
  auto j = Path::fit(demo, {}).to_json();
  j["metadata"] = {{"name", "task path"}};
  const std::string text = j.dump(1);
  ASSERT_GT(text.size(), 200'000u);
  auto r = core.handle({Kind::kImport, text});
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(core.index().entries.size(), 1u);
  EXPECT_EQ(core.index().entries[0].name, "task path");
  r = core.handle({Kind::kImport, std::string(kMaxPathFileBytes + 1, ' ')});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("more than the 16777216 bytes (16 MiB) a path file may have"), std::string::npos) << r.message;
  r = core.handle({Kind::kDelete, "no\x1b[2Jsuch"});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("no path 'no\\x1b[2Jsuch'"), std::string::npos) << r.message;
  EXPECT_EQ(core.index().entries.size(), 1u);
}

// A recording the recorder accepts is never refused by the fit for its size.
TEST_F(PathServerCoreTest, TheFitTakesEveryRecordingTheRecorderAccepts) {
  options_.fit.max_samples = 1000;  // below the 3000 samples of the arc
  options_.max_samples = 5000;
  PathServerCore core(options_);
  ASSERT_TRUE(core.handle({Kind::kRecordStart, "arc"}).ok);
  record_arc(core);
  const auto r = core.handle({Kind::kRecordStop, ""});
  EXPECT_TRUE(r.ok) << r.message;
}

TEST_F(PathServerCoreTest, TheDefaultTaskIsAddedOnlyWhenNothingIsActive) {
  {
    PathServerCore none(options_);
    EXPECT_FALSE(none.add_default_task_if_idle());  // no default task configured
  }
  options_.default_task = fs::path(AVF_SOURCE_DIR) / "configs" / "tasks" / "task1.json";
  PathServerCore core(options_);
  const auto r = core.add_default_task_if_idle();
  ASSERT_TRUE(r);
  ASSERT_TRUE(r->ok) << r->message;
  EXPECT_EQ(r->message.rfind("no active path: added and selected ", 0), 0u) << r->message;
  EXPECT_TRUE(core.active().path);
  EXPECT_FALSE(core.add_default_task_if_idle());  // a path is active now
  EXPECT_EQ(core.index().entries.size(), 1u);

  fs::remove_all(dir_);
  options_.default_task = dir_ / "missing-task.json";
  PathServerCore broken(options_);
  const auto b = broken.add_default_task_if_idle();
  ASSERT_TRUE(b);
  EXPECT_FALSE(b->ok);
  EXPECT_FALSE(broken.active().path);
}

// Before the move, a refused pedal demonstration (too short, lost states, a failed fit)
// threw out of path-server's pedal listener into the middleware's thread; now it is an
// outcome the service reports.
TEST_F(PathServerCoreTest, PedalTeachingStartsAndStopsAndRefusesWithoutThrowing) {
  {
    PathServerCore off(options_);
    EXPECT_FALSE(off.on_pedal(true));
    EXPECT_FALSE(off.index().recording);
  }
  options_.teach_with_pedal = true;
  PathServerCore core(options_);
  EXPECT_FALSE(core.on_pedal(false));  // released while idle: nothing
  auto r = core.on_pedal(true);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->ok);
  EXPECT_EQ(r->message, "recording 'pedal demonstration'");
  EXPECT_FALSE(core.on_pedal(true));  // still held
  r = core.on_pedal(false);           // released at once: nothing recorded
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->ok);
  EXPECT_FALSE(core.index().recording);

  ASSERT_TRUE(core.on_pedal(true));
  record_arc(core);
  r = core.on_pedal(false);
  ASSERT_TRUE(r);
  ASSERT_TRUE(r->ok) << r->message;
  EXPECT_EQ(r->message.rfind("recorded pedal-demonstration-", 0), 0u) << r->message;
}

}  // namespace
}  // namespace avf::path
