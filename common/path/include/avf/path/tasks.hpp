// The experimental tasks of the paper (Sec. IV) as data (configs/tasks/): a reference
// curve on a drawing plane placed relative to the robot base, fitted into a path like a
// demonstration, plus the targets and the ordered segments of the task, so the simulated
// surgeon, path-server and the metrics all read one definition.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include <filesystem>
#include <string>
#include <vector>

#include "avf/path/path.hpp"

namespace avf::path {

struct DrawingPlane {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // base frame [m]
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();      // in-plane axis
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();      // normal x u
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); // away from the surface, toward the tool
  Eigen::Vector3d to_base(double pu, double pv) const { return origin + pu * u + pv * v; }
  // The point of the plane nearest to p (p moved along the normal onto it).
  Eigen::Vector3d project(const Eigen::Vector3d& p) const { return p - (p - origin).dot(normal) * normal; }
};

struct Target {
  double s = 0;                                       // arc length of the centre [m]
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // base frame [m]
  double radius = 0;                                  // [m]
};

enum class SegmentKind { kTrace, kMark, kTransit };

struct Segment {
  SegmentKind kind = SegmentKind::kTrace;
  double s_from = 0, s_to = 0;  // trace: along the path; mark: both the target's s
  int target = -1;              // mark and transit: the target marked / reached
};

struct TaskDefinition {
  int task = 0;                 // 1, 2, 3
  std::string name;
  std::string curve_name;
  DrawingPlane plane;
  Eigen::Vector3d trocar = Eigen::Vector3d::Zero();
  std::vector<DemoSample> demonstration;  // the curve sampled as a demonstration
  Path path;
  std::vector<Target> targets;
  std::vector<Segment> segments;
};

// Loads a task file (and the curve file it names, relative to it). Throws PathError
// naming the file and key for anything malformed or geometrically impossible.
TaskDefinition load_task(const std::filesystem::path& file);

const char* to_string(SegmentKind k);

}  // namespace avf::path
