// path-server's core: the library on disk (atomic writes, crash safety, the persisted
// active path), the demonstration recorder, and the task definitions.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <fstream>

#include "avf/path/library.hpp"
#include "avf/path/recorder.hpp"
#include "avf/path/tasks.hpp"

#ifndef AVF_SOURCE_DIR
#error "AVF_SOURCE_DIR must name the source tree"
#endif

namespace avf::path {
namespace {

namespace fs = std::filesystem;

std::vector<DemoSample> arc_demo(double radius, double turns, int n) {
  std::vector<DemoSample> d;
  for (int k = 0; k < n; ++k) {
    const double th = 2 * M_PI * turns * k / (n - 1);
    d.push_back({k * 1e-3, Eigen::Vector3d(radius * std::cos(th), radius * std::sin(th), 0.0),
                 Eigen::Vector3d(0, 0, -1)});
  }
  return d;
}

class LibraryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("avf_library_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(LibraryTest, AddListLoadSelectAndReopen) {
  const auto demo = arc_demo(0.05, 0.5, 3000);
  const auto p = Path::fit(demo, {});
  std::string a, b;
  {
    Library lib(dir_);
    a = lib.add(p, "Half circle", &demo, {{"resample_step", 0.001}});
    b = lib.add(Path::fit(arc_demo(0.03, 0.25, 2000), {}), "quarter", nullptr, {});
    ASSERT_EQ(lib.list().size(), 2u);
    EXPECT_EQ(lib.record(a).name, "Half circle");
    EXPECT_TRUE(lib.record(a).has_demonstration);
    EXPECT_FALSE(lib.record(b).has_demonstration);
    EXPECT_EQ(lib.select(a).version, 1u);
    EXPECT_EQ(lib.select(b).version, 2u);
    EXPECT_EQ(lib.select(a).version, 3u);
  }
  Library again(dir_);  // as after a restart
  EXPECT_EQ(again.list().size(), 2u);
  EXPECT_TRUE(again.broken().empty());
  EXPECT_EQ(again.active().id, a);
  EXPECT_EQ(again.active().version, 3u);
  const auto loaded = again.load(a);
  EXPECT_DOUBLE_EQ(loaded.length(), p.length());
  EXPECT_EQ(loaded.position(0.07), p.position(0.07));
  // The demonstration was kept beside the path, sample for sample.
  const auto back = demonstration_from_csv(dir_ / (a + ".demo.csv"));
  ASSERT_EQ(back.size(), demo.size());
  EXPECT_EQ(back[1234].position, demo[1234].position);
}

TEST_F(LibraryTest, DeleteAndImport) {
  Library lib(dir_);
  const auto p = Path::fit(arc_demo(0.05, 0.5, 3000), {});
  const auto a = lib.add(p, "one", nullptr, {});
  const auto b = lib.add(p, "two", nullptr, {});
  lib.select(a);
  EXPECT_THROW(lib.remove(a), PathError);  // active
  lib.remove(b);
  EXPECT_FALSE(lib.contains(b));
  EXPECT_FALSE(fs::exists(dir_ / (b + ".path.json")));
  EXPECT_THROW(lib.remove("no-such-path"), PathError);
  const fs::path file = dir_.parent_path() / ("avf_import_" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << p.to_json().dump();
  const auto c = lib.import_file(file);
  EXPECT_NEAR(lib.load(c).length(), p.length(), 0.0);
  std::ofstream(file) << "{\"format\": \"avf-path\"";
  EXPECT_THROW(lib.import_file(file), PathError);
  EXPECT_EQ(lib.list().size(), 2u);  // nothing added by the malformed import
  fs::remove(file);
}

TEST_F(LibraryTest, BrokenFilesAreReportedNotLoaded) {
  {
    Library lib(dir_);
    lib.add(Path::fit(arc_demo(0.05, 0.5, 3000), {}), "good", nullptr, {});
  }
  std::ofstream(dir_ / "junk.path.json") << "{ not json";
  Library lib(dir_);
  EXPECT_EQ(lib.list().size(), 1u);
  ASSERT_EQ(lib.broken().size(), 1u);
  EXPECT_NE(lib.broken()[0].find("junk.path.json"), std::string::npos);
}

TEST_F(LibraryTest, CrashDuringAWriteLeavesEveryEarlierPathIntact) {
  std::string first;
  double first_length = 0;
  {
    Library lib(dir_);
    const auto p = Path::fit(arc_demo(0.05, 0.5, 3000), {});
    first = lib.add(p, "first", nullptr, {});
    first_length = p.length();
    lib.select(first);
  }
  // A child process writes a large path and is killed halfway through the file.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    Library lib(dir_);
    Library::set_write_hook([](const fs::path& f, std::size_t written) {
      if (f.string().find(".path.json") != std::string::npos && written > 100'000) ::raise(SIGKILL);
    });
    const auto big = Path::fit(arc_demo(0.08, 0.9, 20000), {.table_step = 2e-5});
    lib.add(big, "second", nullptr, {});
    lib.select("");
    ::_exit(0);  // not reached
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child was meant to die mid-write";
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  bool temporary_left = false;
  for (const auto& e : fs::directory_iterator(dir_)) temporary_left |= e.path().filename().string().rfind(".tmp-", 0) == 0;
  EXPECT_TRUE(temporary_left) << "the crash should have left a partial temporary file";

  Library lib(dir_);
  EXPECT_TRUE(lib.broken().empty());
  ASSERT_EQ(lib.list().size(), 1u);
  EXPECT_EQ(lib.list()[0].id, first);
  EXPECT_DOUBLE_EQ(lib.load(first).length(), first_length);
  EXPECT_EQ(lib.active().id, first);
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << "temporary file not cleaned";
  }
}

TEST(RecorderTest, RecordsInOrderAndRefusesGaps) {
  Recorder r;
  r.start("demo");
  for (std::uint64_t k = 0; k < 1000; ++k) {
    if (k % 200 == 7) continue;  // 5 single lost states in 1000: 0.5 %, accepted
    r.add(k, k * 1e-3, Eigen::Vector3d(k * 1e-4, 0, 0), Eigen::Vector3d(0, 0, -1));
  }
  const auto ok = r.stop();
  EXPECT_EQ(ok.demonstration.size(), 995u);
  EXPECT_EQ(ok.lost, 5u);
  EXPECT_FALSE(r.recording());

  r.start("gappy");
  for (std::uint64_t k = 0; k < 1000; ++k) {
    if (k >= 400 && k < 480) continue;  // one 80-state gap
    r.add(k, k * 1e-3, Eigen::Vector3d(k * 1e-4, 0, 0), Eigen::Vector3d(0, 0, -1));
  }
  try {
    r.stop();
    FAIL() << "a demonstration with an 80-state gap was accepted";
  } catch (const PathError& e) {
    EXPECT_NE(std::string(e.what()).find("gaps in the sequence numbers: 80"), std::string::npos) << e.what();
  }
  r.start("empty");
  EXPECT_THROW(r.stop(), PathError);
}

TEST(TaskDefinitions, LoadAndMatchTheirDefinition) {
  const fs::path dir = fs::path(AVF_SOURCE_DIR) / "configs" / "tasks";
  // The filleted triangle: 0.045 + 2 * hypot(0.045, 0.078) + 0.045 of polyline, each of
  // the three corners replaces 2 r tan(turn / 2) by r * turn, minus the 15 mm end gap.
  const Eigen::Vector2d p[5] = {{0.0, -0.03}, {-0.045, -0.03}, {0.0, 0.048}, {0.045, -0.03}, {0.0, -0.03}};
  double expected = -0.015;
  for (int i = 0; i < 4; ++i) expected += (p[i + 1] - p[i]).norm();
  for (int i = 1; i < 4; ++i) {
    const Eigen::Vector2d d1 = (p[i] - p[i - 1]).normalized(), d2 = (p[i + 1] - p[i]).normalized();
    const double turn = std::acos(d1.dot(d2));
    expected += 0.003 * turn - 2 * 0.003 * std::tan(turn / 2);
  }
  for (int task = 1; task <= 3; ++task) {
    const auto def = load_task(dir / ("task" + std::to_string(task) + ".json"));
    EXPECT_EQ(def.task, task);
    double polyline = 0;
    for (std::size_t k = 1; k < def.demonstration.size(); ++k) {
      polyline += (def.demonstration[k].position - def.demonstration[k - 1].position).norm();
    }
    EXPECT_NEAR(polyline, expected, 5e-5) << "task " << task;  // chords of the fillets
    // The fit follows the curve within 0.1 mm away from its ends; each end of an open
    // fit comes up to 1 mm short of the demonstration's end point (docs/fixture.md).
    EXPECT_NEAR(def.path.length(), expected, 2.5e-3) << "task " << task;
    double worst = 0;
    for (const auto& d : def.demonstration) {
      const double s = def.path.project_global(d.position);
      if (s > 0.002 && s < def.path.length() - 0.002) worst = std::max(worst, (def.path.position(s) - d.position).norm());
    }
    EXPECT_LT(worst, 1e-4) << "task " << task;
    // The whole path lies on the drawing plane; e_n follows the tool, which points from
    // the trocar down to the tip, so e_b leaves the plane by no more than the tool's tilt.
    Frame f;
    for (double s = 0; s <= def.path.length(); s += 0.002) {
      def.path.evaluate(s, f);
      EXPECT_NEAR(def.plane.normal.dot(f.position - def.plane.origin), 0.0, 2e-5);
      const Eigen::Vector3d axis = (f.position - def.trocar).normalized();
      const double sin_tilt = axis.cross(-def.plane.normal).norm();
      const Eigen::Vector3d projected = (axis - axis.dot(f.e_t) * f.e_t).normalized();
      EXPECT_NEAR((f.e_n - projected).norm(), 0.0, 2e-3);
      EXPECT_LE(std::abs(f.e_b.dot(def.plane.normal)), sin_tilt + 1e-3);
    }
    if (task == 1) {
      ASSERT_EQ(def.segments.size(), 1u);
      EXPECT_EQ(def.segments[0].kind, SegmentKind::kTrace);
      EXPECT_TRUE(def.targets.empty());
    } else {
      ASSERT_EQ(def.targets.size(), 6u);
      const double spacing = (def.path.length() - 0.04) / 5;
      for (int k = 0; k < 6; ++k) {
        EXPECT_NEAR(def.targets[k].s, 0.02 + k * spacing, 1e-12);
        EXPECT_NEAR((def.targets[k].centre - def.path.position(def.targets[k].s)).norm(), 0.0, 1e-12);
        EXPECT_DOUBLE_EQ(def.targets[k].radius, 0.004);
      }
      // Clockwise seen from above the plane: the signed area of the targets is negative.
      double area = 0;
      for (int k = 0; k < 6; ++k) {
        const Eigen::Vector3d a = def.targets[k].centre - def.plane.origin, b = def.targets[(k + 1) % 6].centre - def.plane.origin;
        area += a.dot(def.plane.u) * b.dot(def.plane.v) - a.dot(def.plane.v) * b.dot(def.plane.u);
      }
      EXPECT_LT(area, 0.0);
    }
    if (task == 2) {
      ASSERT_EQ(def.segments.size(), 6u);
      for (const auto& s : def.segments) EXPECT_EQ(s.kind, SegmentKind::kMark);
    }
    if (task == 3) {
      // mark, trace, transit for each of the first five targets, then the last mark.
      ASSERT_EQ(def.segments.size(), 16u);
      for (int k = 0; k < 5; ++k) {
        EXPECT_EQ(def.segments[3 * k].kind, SegmentKind::kMark);
        EXPECT_EQ(def.segments[3 * k + 1].kind, SegmentKind::kTrace);
        EXPECT_EQ(def.segments[3 * k + 2].kind, SegmentKind::kTransit);
        EXPECT_EQ(def.segments[3 * k + 2].target, k + 1);
        EXPECT_NEAR(def.segments[3 * k + 1].s_to - def.segments[3 * k + 1].s_from,
                    0.5 * (def.targets[k + 1].s - def.targets[k].s), 1e-12);
      }
    }
  }
}

TEST(TaskDefinitions, MalformedFilesNameTheProblem) {
  const fs::path dir = fs::temp_directory_path() / ("avf_tasks_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "curve.json") << R"({"plane": {"origin": [0,0,0], "u_axis": [0,0,1], "normal": [0,0,1]},
      "trocar": [0,0,0.2], "polyline": [[0,0],[0.1,0]], "corner_radius": 0.003, "sample_step": 0.0005})";
  std::ofstream(dir / "t.json") << R"({"task": 1, "curve": "curve.json", "sequence": "trace"})";
  try {
    load_task(dir / "t.json");
    FAIL();
  } catch (const PathError& e) {
    EXPECT_NE(std::string(e.what()).find("u_axis is parallel"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "t.json") << R"({"task": 4, "curve": "curve.json"})";
  EXPECT_THROW(load_task(dir / "t.json"), PathError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace avf::path
