// Unit tests of the surgeon's motion (common/sim/src/motion.cpp, smoothing.hpp): the
// shapes, the speed law, the reference of each kind of step and the hand law.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "avf/sim/motion.hpp"
#include "avf/sim/smoothing.hpp"

namespace avf::sim {
namespace {

path::TaskDefinition task(int k) {
  return path::load_task(std::string(AVF_SOURCE_DIR) + "/configs/tasks/task" + std::to_string(k) + ".json");
}

TEST(Smoothing, ApproachIsTheExactFirstOrderStep) {
  EXPECT_DOUBLE_EQ(approach(0.0, 1.0, 0.1, 0.1), 1.0 - std::exp(-1.0));
  // Two half steps make one whole step.
  EXPECT_NEAR(approach(approach(0.0, 1.0, 0.05, 0.1), 1.0, 0.05, 0.1), approach(0.0, 1.0, 0.1, 0.1), 1e-15);
  EXPECT_EQ(approach(0.3, 2.0, 0.001, 0.0), 2.0);  // no time constant: at once
  EXPECT_EQ(approach(0.3, 2.0, 0.0, 0.1), 0.3);    // no time: no change
}

TEST(Smoothing, MinimumJerkRunsFromZeroToOneSymmetrically) {
  EXPECT_EQ(min_jerk(-1.0), 0.0);
  EXPECT_EQ(min_jerk(0.0), 0.0);
  EXPECT_DOUBLE_EQ(min_jerk(0.5), 0.5);
  EXPECT_EQ(min_jerk(1.0), 1.0);
  EXPECT_EQ(min_jerk(2.0), 1.0);
  for (double x = 0.05; x < 1.0; x += 0.05) {
    EXPECT_NEAR(min_jerk(x) + min_jerk(1.0 - x), 1.0, 1e-12);
    EXPECT_GT(min_jerk(x), min_jerk(x - 0.05));
  }
}

TEST(SpeedLaw, StraightAtTheTracingSpeedSlowerInTightCornersByTheCubeRoot) {
  MotionParams m;
  const double scale = 0.8 + 0.4 * 0.5;
  const double v0 = m.trace_speed * scale;
  // Along Task 1's curve: v0 where the radius of curvature is at least corner_radius_ref,
  // v0 (R / R_ref)^(1/3) where it is tighter (the radius from the tangent's turn over
  // +-1 mm, as the law takes it).
  const auto t = task(1);
  int straight = 0, corners = 0;
  for (double s = 0.002; s < t.path.length() - 0.002; s += 0.001) {
    const double v = tracing_speed(t.path, s, m, scale);
    path::Frame a, b;
    t.path.evaluate(s - 1e-3, a);
    t.path.evaluate(s + 1e-3, b);
    const double radius = 2e-3 / (b.e_t - a.e_t).norm();
    if (radius >= m.corner_radius_ref) {
      EXPECT_EQ(v, v0);
      ++straight;
    } else {
      EXPECT_NEAR(v, v0 * std::cbrt(radius / m.corner_radius_ref), 1e-9);
      EXPECT_LT(v, v0);
      ++corners;
    }
  }
  EXPECT_GT(straight, 10);
  EXPECT_GT(corners, 10);
}

// Runs `step` of task 1 with the tip held at `tip` until it completes or `max_s` [s].
struct StepRun {
  MotionOutput last;
  double t = 0;
  bool done = false;
};
StepRun run_step(ReferenceMotion& motion, Step& step, const path::TaskDefinition& t, const Eigen::Vector3d& tip,
                 bool in_contact, double contact_force, double max_s, double dt = 1e-3) {
  StepRun r;
  motion.begin_step(step);
  while (r.t < max_s) {
    motion.update(step, t, tip, in_contact, contact_force, Eigen::Vector2d::Zero(), dt, r.last);
    r.t += dt;
    if (r.last.next) {
      r.done = true;
      break;
    }
  }
  return r;
}

TEST(ReferenceMotion, AMoveFollowsTheMinimumJerkProfileFromTheIntendedPoint) {
  const auto t = task(1);
  ReferenceMotion motion;
  MotionParams m;
  motion.configure(m, 1.0);
  const Eigen::Vector3d here(0.50, 0.0, 0.06);
  motion.start(here, 0.0);
  Step st;
  st.phase = Phase::kMove;
  st.from = Eigen::Vector3d(9, 9, 9);  // replaced by where the intended point is
  st.to = here + Eigen::Vector3d(0.02, 0.0, 0.0);
  st.duration = 1.0;
  motion.begin_step(st);
  EXPECT_EQ(st.from, here);
  MotionOutput out;
  for (int k = 1; k <= 500; ++k) motion.update(st, t, here, false, 0.0, Eigen::Vector2d::Zero(), 1e-3, out);
  EXPECT_NEAR((out.reference - here).x(), 0.02 * min_jerk(0.5), 1e-12);
  EXPECT_FALSE(out.next);
  EXPECT_FALSE(out.tracing);
  EXPECT_EQ(out.press, 0.0);
  for (int k = 501; k <= 1000; ++k) motion.update(st, t, here, false, 0.0, Eigen::Vector2d::Zero(), 1e-3, out);
  EXPECT_TRUE(out.next);
  EXPECT_LT((out.reference - st.to).norm(), 1e-12);
}

TEST(ReferenceMotion, ATraceWaitsForALaggingToolAndPushesHarder) {
  const auto t = task(1);
  MotionParams m;
  ReferenceMotion motion;
  motion.configure(m, 1.0);
  motion.start(t.path.position(0.0), 0.0);
  Step st;
  st.phase = Phase::kTrace;
  st.s_from = 0.0;
  st.s_to = t.path.length();
  // The tool stays at the start: once the intended point leads by max_lead it slows to
  // a stop (the speed decays over 0.15 s: at most 0.15 s * trace_speed further), the
  // extra push builds up to its maximum, and the step does not end.
  const auto r = run_step(motion, st, t, t.path.position(0.0), true, 1.5, 5.0);
  EXPECT_FALSE(r.done);
  EXPECT_TRUE(r.last.tracing);
  EXPECT_EQ(r.last.press, m.press_force);
  const double stopped_at = motion.s_ref();
  EXPECT_GT(stopped_at, m.max_lead);
  EXPECT_LT(stopped_at, m.max_lead + 0.15 * m.trace_speed + 1e-4);
  EXPECT_EQ(motion.effort(), m.extra_push_max);
  MotionOutput later;
  motion.update(st, t, t.path.position(0.0), true, 1.5, Eigen::Vector2d::Zero(), 1e-3, later);
  EXPECT_NEAR(motion.s_ref(), stopped_at, 1e-9);  // waiting
  // A tool that keeps up: the trace reaches the end and completes.
  ReferenceMotion follow;
  follow.configure(m, 1.0);
  follow.start(t.path.position(0.0), 0.0);
  follow.begin_step(st);
  MotionOutput out;
  double time = 0;
  Eigen::Vector3d tip = t.path.position(0.0);
  for (; time < 60 && !out.next; time += 1e-3) {
    follow.update(st, t, tip, true, 1.5, Eigen::Vector2d::Zero(), 1e-3, out);
    tip = out.reference;
  }
  EXPECT_TRUE(out.next);
  // At about the tracing speed (slower in corners).
  EXPECT_GT(time, t.path.length() / m.trace_speed);
  EXPECT_LT(time, 3 * t.path.length() / m.trace_speed);
}

TEST(ReferenceMotion, AMarkCountsAfterTheDwellAboveTheThresholdOrIsGivenUp) {
  const auto t = task(2);
  MotionParams m;
  ReferenceMotion motion;
  motion.configure(m, 1.0);
  const Eigen::Vector3d c = t.targets[0].centre;
  motion.start(c, t.targets[0].s);
  Step st;
  st.phase = Phase::kMark;
  st.target = 0;
  st.to = c;
  st.s_from = st.s_to = t.targets[0].s;
  const auto pressed = run_step(motion, st, t, c, true, m.mark_force_threshold + 0.1, 10.0);
  ASSERT_TRUE(pressed.done);
  EXPECT_TRUE(pressed.last.mark_done);
  EXPECT_FALSE(pressed.last.mark_given_up);
  EXPECT_NEAR(pressed.t, m.mark_dwell_s, 2e-3);
  EXPECT_EQ(pressed.last.press, m.mark_force);
  // Below the threshold: given up after phase_timeout_s.
  const auto light = run_step(motion, st, t, c, true, m.mark_force_threshold - 0.1, 10.0);
  ASSERT_TRUE(light.done);
  EXPECT_TRUE(light.last.mark_given_up);
  EXPECT_NEAR(light.t, m.phase_timeout_s, 2e-3);
}

TEST(ReferenceMotion, ATouchDownPositionsFirstThenPresses) {
  const auto t = task(2);
  MotionParams m;
  ReferenceMotion motion;
  motion.configure(m, 1.0);
  const Eigen::Vector3d c = t.targets[0].centre;
  const Eigen::Vector3d above = c + m.hover_height * t.plane.normal;
  motion.start(above, t.targets[0].s);
  Step st;
  st.phase = Phase::kTouchDown;
  st.target = 0;
  st.from = above;
  st.to = c;
  st.duration = 0.3;
  // The tip stays 3 mm beside the aim point: it never counts as placed, the reference
  // holds just above the paper, and the step is given up after duration + phase_timeout_s.
  const Eigen::Vector3d beside = c + 0.003 * t.plane.u;
  const auto off = run_step(motion, st, t, beside, false, 0.0, 20.0);
  ASSERT_TRUE(off.done);
  EXPECT_FALSE(motion.placed());
  EXPECT_NEAR(off.t, st.duration + m.phase_timeout_s, 2e-3);
  EXPECT_EQ(off.last.press, 0.0);
  EXPECT_NEAR((off.last.reference - c).dot(t.plane.normal), 1e-3, 1e-12);
  // Over the aim point and in contact: placed at the end of the descent, then pressing
  // up to mark_force over 0.3 s, and done.
  const auto on = run_step(motion, st, t, c + 1e-3 * t.plane.normal, true, m.mark_force, 20.0);
  ASSERT_TRUE(on.done);
  EXPECT_TRUE(motion.placed());
  EXPECT_NEAR(on.t, st.duration + 0.3, 3e-3);
  EXPECT_NEAR(on.last.press, m.mark_force, 1e-12);
  EXPECT_LT((on.last.reference - c).norm(), 1e-12);
}

TEST(ReferenceMotion, TheFeedForwardPushesAlongThePlannedMotionInThePlane) {
  const auto t = task(1);
  MotionParams m;
  ReferenceMotion motion;
  motion.configure(m, 1.0);
  const Eigen::Vector3d here = t.path.position(0.0);
  motion.start(here, 0.0);
  Step st;
  st.phase = Phase::kMove;
  st.to = here + 0.02 * t.plane.u + 0.01 * t.plane.normal;
  st.duration = 1.0;
  motion.begin_step(st);
  MotionOutput out;
  Eigen::Vector3d push = Eigen::Vector3d::Zero();
  for (int k = 0; k < 500; ++k) {
    motion.update(st, t, here, false, 0.0, Eigen::Vector2d::Zero(), 1e-3, out);
    push = motion.feed_forward(here, t.plane.normal, 1e-3, true);
  }
  EXPECT_NEAR(push.dot(t.plane.normal), 0.0, 1e-12);  // in the plane only
  EXPECT_NEAR(push.norm(), m.push_force, 1e-9);       // fast enough: the full push
  EXPECT_GT(push.dot(t.plane.u), 0.99 * m.push_force);
  EXPECT_EQ(motion.feed_forward(here, t.plane.normal, 1e-3, false), Eigen::Vector3d::Zero());
}

TEST(HandImpedance, PressingAimsBelowThePaperAndCoContractionStiffens) {
  HandParams h;
  h.mass = 0;
  HandImpedance hand;
  hand.configure(h);
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  HandInput in;
  in.tip = Eigen::Vector3d(0.5, 0, 0.06);
  in.aim = in.tip;
  in.paper_normal = &n;
  in.press = 2.0;
  in.dt = 1e-3;
  Eigen::Vector3d f;
  for (int k = 0; k < 5000; ++k) f = hand.force(in);  // the press builds up (0.15 s)
  EXPECT_NEAR(hand.press(), 2.0, 1e-9);
  EXPECT_NEAR(f.z(), -2.0, 1e-9);  // K * (-F / K)
  EXPECT_NEAR((hand.intended() - in.tip).z(), -2.0 / h.stiffness, 1e-12);
  // Co-contracted, the same displacement gives a stiffer pull (s_c = 1 + 1.0 * c).
  in.press = 0;
  in.paper_normal = nullptr;
  in.aim = in.tip + Eigen::Vector3d(0.001, 0, 0);
  in.co_contraction = 0.7;
  HandImpedance stiff;
  stiff.configure(h);
  f = stiff.force(in);
  EXPECT_NEAR(f.x(), (1 + 0.7) * h.stiffness * 0.001, 1e-9);
}

TEST(HandImpedance, SaturatesAndNeverOutputsNonFinite) {
  HandParams h;
  HandImpedance hand;
  hand.configure(h);
  HandInput in;
  in.aim = Eigen::Vector3d(1.0, 0, 0);
  in.dt = 1e-3;
  EXPECT_NEAR(hand.force(in).norm(), h.max_force, 1e-9);
  in.aim = Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  EXPECT_EQ(hand.force(in), Eigen::Vector3d::Zero());
}

TEST(HandImpedance, TheAccelerationTermUsesTheFilteredBackwardDifference) {
  HandParams h;
  h.stiffness = 300;
  h.damping = 10;
  h.mass = 0.5;
  h.accel_filter_s = 0.01;
  h.cocontraction_stiffening = 0;
  HandImpedance hand;
  hand.configure(h);
  hand.sense(Eigen::Vector3d::Zero(), 1e-3);
  const Eigen::Vector3d v(0.01, 0, 0);
  hand.sense(v, 1e-3);
  HandInput in;
  in.tip_velocity = v;
  in.dt = 1e-3;
  // a_raw = 10 m/s^2, filtered by dt / (tau + dt) = 1/11.
  const Eigen::Vector3d f = hand.force(in);
  EXPECT_NEAR(f.x(), -10 * 0.01 - 0.5 * 10.0 / 11.0, 1e-9);
  // reset(): nothing carried over.
  hand.reset();
  hand.sense(v, 1e-3);
  EXPECT_NEAR(hand.force(in).x(), -10 * 0.01, 1e-12);
}

}  // namespace
}  // namespace avf::sim
