// The task definitions (common/path/src/tasks.cpp): the shipped Tasks 1-3 and malformed files.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "avf/path/tasks.hpp"

#ifndef AVF_SOURCE_DIR
#error "AVF_SOURCE_DIR must name the source tree"
#endif

namespace avf::path {
namespace {

namespace fs = std::filesystem;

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
