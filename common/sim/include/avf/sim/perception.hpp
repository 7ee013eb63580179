// What the simulated surgeon sees and feels, and how it corrects the intended point.
//
// Seen: the person corrects, slowly, the tip error they see beyond a dead band: fully
// while positioning for a touch-down (in 3-D, seen from above and from the side), across
// the line (with a leak, so that it stays a nudge) while tracing. The drift and the tremor
// are what they do not see: the line is where they believe it is.
//
// Felt: the fixture's force across the line, in the plane of the paper, at the tool's
// nearest path point, low-passed over guidance_filter_s, is information. Above
// guidance_felt the visual correction does not wind up against it (an integrating visual
// loop would otherwise push the tip through any corridor to wherever the person
// misjudges the target), and while it pushes, the person's misjudgement across the line
// fades over guidance_recentre_s (they practised with the corridor and know the line lies
// beyond the push); what they learnt fades over guidance_memory_s once it stops. Along
// the line the fixture's virtual mass carries the tool, which says nothing about where
// the line is; the normal part is the paper's and the pressing's business. Without a
// fixture nothing of this acts.
//
// Real-time: update() allocates nothing and never throws.
#pragma once

#include <Eigen/Core>

#include "avf/path/tasks.hpp"
#include "avf/sim/params.hpp"
#include "avf/sim/plan.hpp"

namespace avf::sim {

struct PerceptionInput {
  const path::TaskDefinition* task = nullptr;  // the running task (not null)
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  Eigen::Vector3d fixture_force = Eigen::Vector3d::Zero();  // felt on the tool [N]
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();      // the planned point this tick [m]
  Phase phase = Phase::kDone;  // of the step now running (kDone once the plan ran out)
  bool placed = false;         // touch-down: positioned, now pressing (no more positioning)
  double s_ref = 0;            // trace: the intended arc length [m]
  Eigen::Vector2d drift = Eigen::Vector2d::Zero();  // where the person misplaces the line (u, v) [m] ...
  Eigen::Vector2d aim = Eigen::Vector2d::Zero();    // ... and the target (u, v) [m]
  double dt = 0;
};

class Perception {
 public:
  void configure(const MotionParams& params) { p_ = params; }
  // Nothing seen or felt carried over.
  void reset();
  // A trial starts with the tip's nearest path point at arc length s_tip.
  void start(double s_tip) { s_felt_ = s_tip; }
  void update(const PerceptionInput& in);

  // drift + aim less what felt guidance taught: where the person misplaces the line or
  // the target (u, v) [m].
  Eigen::Vector2d misjudgement(const Eigen::Vector2d& drift, const Eigen::Vector2d& aim) const {
    return drift + aim + learnt_;
  }
  const Eigen::Vector2d& learnt() const { return learnt_; }          // (u, v) [m], added to drift + aim
  const Eigen::Vector3d& correction() const { return correction_; }  // visual correction, base frame [m]
  const Eigen::Vector3d& guidance() const { return guidance_; }      // felt force, in plane, low-passed [N]

 private:
  MotionParams p_;
  double s_felt_ = 0;  // the tip's nearest path point (warm-started)
  Eigen::Vector3d guidance_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d learnt_ = Eigen::Vector2d::Zero();
  Eigen::Vector3d correction_ = Eigen::Vector3d::Zero();
};

}  // namespace avf::sim
