// Test helper: a point-mass tool tip on a paper plane, for running the surgeon and the
// trial runner without the robot (tests/sim/surgeon_loop.hpp has the real one). The tip
// is a 0.4 kg mass with 6 N*s/m of damping; below the paper a stiff, damped contact
// (3000 N/m) with viscous friction along it.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <string>

#include "avf/path/tasks.hpp"
#include "avf/sim/surgeon.hpp"

namespace avf::sim::testing {

inline path::TaskDefinition load_test_task(int k) {
  return path::load_task(std::string(AVF_SOURCE_DIR) + "/configs/tasks/task" + std::to_string(k) + ".json");
}

struct PointPlant {
  path::DrawingPlane plane;
  Eigen::Vector3d x = Eigen::Vector3d(0.50, 0.0, 0.06), v = Eigen::Vector3d::Zero();
  std::int64_t stamp_ns = 0;

  // The state the surgeon measures now.
  SurgeonInput sense() const {
    SurgeonInput in;
    in.stamp_ns = stamp_ns;
    in.tip_position = x;
    in.tip_velocity = v;
    const double h = (x - plane.origin).dot(plane.normal);
    in.in_contact = h < 0;
    in.contact_force = h < 0 ? 3000 * -h : 0.0;
    return in;
  }
  // One 1 ms step under the hand force.
  void step(const Eigen::Vector3d& hand) {
    const double dt = 1e-3;
    Eigen::Vector3d f = hand - 6.0 * v;
    const double h = (x - plane.origin).dot(plane.normal);
    if (h < 0) {
      const double vn = v.dot(plane.normal);
      f += (3000 * -h - 20 * std::min(vn, 0.0)) * plane.normal;
      f -= 20 * (v - vn * plane.normal);
    }
    v += f / 0.4 * dt;
    x += v * dt;
    stamp_ns += 1'000'000;
  }
};

}  // namespace avf::sim::testing
