// The simulated surgeon's plan: a task (paper Sec. IV, Tasks 1-3) as the steps a person
// performs it in: moves in the air, touch-downs, traces on the paper, hovering traces
// just above it, marks, and the co-contraction before a Task 3 transit.
//
//   Task 1: move above the curve's start (its end with motion.reverse), touch down,
//           trace to the other end, lift.
//   Task 2: per target in the task's order: above it (from the previous target a hover
//           trace along the curve, hover_height above the paper, inside the fixture's
//           normal corridor), touch down, mark, lift.
//   Task 3: per the task's segments: mark, trace toward the next target, co-contract on
//           the path (muscle.clutch_lead_s), lift to transit_height (beyond the normal
//           corridor), move over the next target, touch down (relaxing near it), mark.
//   Every task ends with a lift by hover_height.
//
// Moves and touch-downs follow a minimum-jerk profile over |to - from| / speed (at
// least 0.3 s; touch-downs at half speed), speed = move_speed * speed_scale.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "avf/path/tasks.hpp"
#include "avf/sim/params.hpp"

namespace avf::sim {

enum class Phase {
  kIdle,       // no trial: the hand holds the tool where it was
  kMove,       // point-to-point move in the air
  kTouchDown,  // descending onto the paper
  kTrace,      // tracing the curve in contact
  kHoverTrace, // following the curve a little above the paper (Task 2, between targets)
  kMark,       // pressing on a target centre
  kCoContract, // Task 3: contracting before a transit
  kDone,       // task finished: holding
};
const char* to_string(Phase p);

struct Step {
  Phase phase = Phase::kMove;
  int segment = -1;  // index into the task's segments (-1: approach / final lift)
  int target = -1;   // the target this step works toward (-1: none)
  Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();  // kMove, kTouchDown; kMark, kCoContract: `to`
  double s_from = 0, s_to = 0;  // kTrace, kHoverTrace; the other phases: where on the path (from, to) it works
  double duration = 0;          // kMove, kTouchDown: min-jerk duration; kCoContract: hold [s]
  bool transit = false;         // part of a Task 3 transit
  bool relax_near_end = false;  // muscles relax once within relax_distance of `to`
};

// Fills `steps` with the plan of `task` performed by a subject with `params`, starting
// from the tip at `start` (base frame) [m]. Allocates. Precondition: the task has a path
// and, for Tasks 2 and 3, targets and segments that name them (path::load_task checks).
void plan_task(const path::TaskDefinition& task, const SurgeonParams& params, const Eigen::Vector3d& start,
               std::vector<Step>& steps);

// The target the person aims at during `step` (moving to it, touching down on it,
// marking it), -1 for none (tracing, hovering, co-contracting).
int aimed_target(const Step& step);

}  // namespace avf::sim
