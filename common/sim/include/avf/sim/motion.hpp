// How the simulated surgeon moves the tool: where the hand means the tip to be at each
// moment of a plan step (ReferenceMotion, with the speed law of drawing and the learned
// feed-forward push) and the force the hand then applies on the tool (HandImpedance).
//
// Hand law (base frame, the force the hand applies on the tool at the tip):
//
//   f_hand = s_c K (x_d - x) + s_c D (x_d' - x') - m_h x'' + f_push  |f_hand| <= max_force
//
//   x, x'   measured tip position and velocity
//   x''     backward difference of x', low-passed (time constant accel_filter_s)
//   x_d     the intended point: the reference of this module plus the offsets the
//           surgeon adds (tremor, drift, aim, visual correction), below the surface by
//           press / (s_c K) while the hand means to press
//   x_d'    backward difference of x_d
//   s_c     1 + cocontraction_stiffening * c: co-contraction stiffens the hand
//   f_push  the person's learned model of the tool: push_force along the planned motion
//           (the tool's joint and paper friction need about 1-3 N to move it), plus,
//           while tracing, an effort that builds up while the tool lags behind
//
// Real-time: after configure() nothing here allocates or throws.
#pragma once

#include <Eigen/Core>

#include "avf/path/tasks.hpp"
#include "avf/sim/params.hpp"
#include "avf/sim/plan.hpp"

namespace avf::sim {

// Two-thirds power law of drawing (Lacquaniti, Terzuolo, Viviani 1983): along the path
// at arc length s the person traces at trace_speed * speed_scale where the radius of
// curvature is at least corner_radius_ref, slower by (R / corner_radius_ref)^(1/3) where
// it is tighter (v ~ R^(1/3)) [m/s].
double tracing_speed(const path::Path& path, double s, const MotionParams& motion, double speed_scale);

// What the reference motion asks of the rest of the surgeon on this tick.
struct MotionOutput {
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();  // the planned point, no noise, no press [m]
  double press = 0;           // the normal force the hand means to press with [N]
  bool tracing = false;       // a trace step runs (the tracking error applies)
  bool in_transit = false;    // Task 3: between leaving the path and touching down again
  bool mark_done = false;     // the mark of this step is complete ...
  bool mark_given_up = false; // ... (given up: no press above the threshold in phase_timeout_s)
  bool next = false;          // the step is complete: go on to the next
};

// The reference of each plan step: minimum-jerk moves; touch-downs that position the tip
// just above the point aimed at before pressing (pressed too early, friction would pin
// the tip where it touched); traces whose intended point runs ahead of the tool at the
// speed law, waits when it leads by max_lead and pushes harder while the tool lags;
// marks held until the contact force stayed above the threshold for mark_dwell_s.
class ReferenceMotion {
 public:
  void configure(const MotionParams& params, double speed_scale);
  // A trial starts with the tip at `tip`, its nearest path point at arc length s_tip.
  void start(const Eigen::Vector3d& tip, double s_tip);
  // At rest (the robot was put back): no effort carried over.
  void rest() { effort_ = 0; }
  // `step` begins now: moves continue from where the intended point is (step.from is
  // set to it); traces start at their s_from.
  void begin_step(Step& step);
  // One tick of `step` of `task`, dt [s] after the last: the tool's tip, its contact, and
  // `seen`, where the person misplaces the line (u, v) [m] (touch-downs aim there).
  void update(const Step& step, const path::TaskDefinition& task, const Eigen::Vector3d& tip, bool in_contact,
              double contact_force, const Eigen::Vector2d& seen, double dt, MotionOutput& out);
  // The learned feed-forward push (in the plane of the paper, `normal` its normal) this
  // tick [N]: along the planned motion, or, hovering while the intended point waits, from
  // the tool toward it; zero unless `active`. Call once per tick after update().
  Eigen::Vector3d feed_forward(const Eigen::Vector3d& tip, const Eigen::Vector3d& normal, double dt, bool active);

  const Eigen::Vector3d& reference() const { return base_; }
  double s_here() const { return s_here_; }  // where on the path the person works now [m]
  double s_ref() const { return s_ref_; }    // trace: the intended arc length [m]
  bool placed() const { return placed_; }    // touch-down: positioned, now pressing
  double effort() const { return effort_; }  // the extra push while the tool lags [N]

 private:
  MotionParams p_;
  double speed_scale_ = 1.0;
  double step_t_ = 0;       // since the step began (trace: since the intended point arrived) [s]
  Eigen::Vector3d base_ = Eigen::Vector3d::Zero();  // the planned point (no noise, no press)
  Eigen::Vector3d base_prev_ = Eigen::Vector3d::Zero();
  double s_here_ = 0;       // where on the path the person works now (drift)
  double s_ref_ = 0;        // intended arc length on the curve (trace / hover trace)
  double s_tip_ = 0;        // the tip's projection (warm-started)
  double s_dot_ = 0;
  double dwell_ = 0;        // mark: time above the force threshold
  bool placed_ = false;     // touch-down: positioned, now pressing
  double press_t_ = 0;
  double effort_ = 0;       // extra push while the tool lags along the curve [N]
  bool hover_waiting_ = false;  // hovering, the intended point waits for the lagging tool
};

// What the hand is told on one tick.
struct HandInput {
  Eigen::Vector3d tip = Eigen::Vector3d::Zero(), tip_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d aim = Eigen::Vector3d::Zero();  // reference + offsets: x_d before pressing [m]
  const Eigen::Vector3d* paper_normal = nullptr;  // the paper's normal; null: no task, no pressing
  double press = 0;           // normal force the hand means to press with [N] (approached over 0.15 s)
  double co_contraction = 0;  // c [MVC]
  Eigen::Vector3d push = Eigen::Vector3d::Zero();  // feed-forward target [N] (approached over 0.1 s)
  double dt = 0;              // [s]
};

// The hand law above.
class HandImpedance {
 public:
  // Keeps the filters' values; the next tick starts the differences afresh.
  void configure(const HandParams& params);
  // Takes hold of the tool with nothing carried over (the robot was put back).
  void reset();
  // A trial starts: no press, no push, no intended point carried over.
  void start_trial();
  // Lets go of the intended point (the next tick's x_d' is zero).
  void release() { have_x_d_ = false; }
  // The measured tip velocity of this tick, dt [s] after the last (the x'' estimate).
  void sense(const Eigen::Vector3d& tip_velocity, double dt);
  // f_hand for this tick [N]; never non-finite (zero instead).
  Eigen::Vector3d force(const HandInput& in);
  const Eigen::Vector3d& intended() const { return x_d_prev_; }  // x_d of the last force() [m]
  double press() const { return press_; }

 private:
  HandParams p_;
  double press_ = 0;        // normal force the hand currently means to press with [N]
  Eigen::Vector3d push_ = Eigen::Vector3d::Zero();  // feed-forward force [N]
  Eigen::Vector3d x_d_prev_ = Eigen::Vector3d::Zero();
  bool have_x_d_ = false;
  Eigen::Vector3d v_prev_ = Eigen::Vector3d::Zero(), accel_ = Eigen::Vector3d::Zero();
  bool have_v_ = false;
};

}  // namespace avf::sim
