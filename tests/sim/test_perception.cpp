// Unit tests of what the simulated surgeon sees and feels (common/sim/src/perception.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "avf/sim/perception.hpp"

namespace avf::sim {
namespace {

path::TaskDefinition task(int k) {
  return path::load_task(std::string(AVF_SOURCE_DIR) + "/configs/tasks/task" + std::to_string(k) + ".json");
}

struct Scene {
  path::TaskDefinition t = task(1);
  Eigen::Vector3d across;  // in the plane, across the line at its start
  Eigen::Vector2d across_uv;
  Scene() {
    path::Frame f;
    t.path.evaluate(0.0, f);
    across = t.plane.normal.cross(f.e_t).normalized();
    across_uv = Eigen::Vector2d(across.dot(t.plane.u), across.dot(t.plane.v));
  }
  PerceptionInput at_start(Phase phase) const {
    PerceptionInput in;
    in.task = &t;
    in.tip = t.path.position(0.0);
    in.reference = in.tip;
    in.phase = phase;
    in.dt = 1e-3;
    return in;
  }
};

TEST(Perception, WithoutAForceNothingIsLearnt) {
  Scene sc;
  Perception p;
  p.configure(MotionParams{});
  p.start(0.0);
  PerceptionInput in = sc.at_start(Phase::kMove);
  in.drift = Eigen::Vector2d(1e-3, -1e-3);
  for (int k = 0; k < 2000; ++k) p.update(in);
  EXPECT_EQ(p.learnt(), Eigen::Vector2d::Zero());
  EXPECT_EQ(p.misjudgement(in.drift, in.aim), in.drift);
  EXPECT_EQ(p.guidance(), Eigen::Vector3d::Zero());
}

TEST(Perception, AFeltPushAcrossTheLineRemovesTheMisjudgementAcrossItOnly) {
  Scene sc;
  MotionParams m;
  Perception p;
  p.configure(m);
  p.start(0.0);
  PerceptionInput in = sc.at_start(Phase::kMark);
  in.drift = 1e-3 * sc.across_uv + 0.5e-3 * Eigen::Vector2d(-sc.across_uv.y(), sc.across_uv.x());
  in.fixture_force = 1.0 * sc.across + 5.0 * sc.t.plane.normal;  // the normal part is not felt as guidance
  for (int k = 0; k < 3000; ++k) p.update(in);
  EXPECT_NEAR(p.guidance().dot(sc.t.plane.normal), 0.0, 1e-12);
  EXPECT_NEAR(p.guidance().norm(), 1.0, 1e-3);
  const Eigen::Vector2d left = p.misjudgement(in.drift, in.aim);
  EXPECT_LT(std::abs(left.dot(sc.across_uv)), 1e-6);                 // across: gone
  EXPECT_NEAR(std::abs(left.dot(Eigen::Vector2d(-sc.across_uv.y(), sc.across_uv.x()))), 0.5e-3, 1e-9);  // along: kept
  // Below guidance_felt nothing is learnt; what was learnt fades over guidance_memory_s.
  const Eigen::Vector2d learnt = p.learnt();
  in.fixture_force = 0.1 * sc.across;
  for (int k = 0; k < 3000; ++k) p.update(in);  // the low-pass falls below 0.3 N within ~0.4 s
  EXPECT_LT(p.learnt().norm(), std::exp(-2.5 / m.guidance_memory_s) * learnt.norm());
  EXPECT_GT(p.learnt().norm(), std::exp(-3.0 / m.guidance_memory_s) * learnt.norm() * 0.99);
}

TEST(Perception, PositioningCorrectsTheErrorSeenBeyondTheDeadBand) {
  Scene sc;
  MotionParams m;
  Perception p;
  p.configure(m);
  p.start(0.0);
  PerceptionInput in = sc.at_start(Phase::kTouchDown);
  const Eigen::Vector3d tip = in.reference - 0.004 * sc.t.plane.u;  // 4 mm short of the aim point
  in.tip = tip;
  p.update(in);
  const Eigen::Vector3d step = p.correction();
  EXPECT_NEAR(step.norm(), (0.004 - m.visual_dead_band) * 1e-3 / m.visual_time_constant_s, 1e-12);
  EXPECT_GT(step.dot(sc.t.plane.u), 0.0);  // toward the aim point
  for (int k = 0; k < 100000; ++k) p.update(in);
  EXPECT_NEAR(p.correction().norm(), m.visual_max_correction, 1e-12);  // limited
  // Placed (pressing) or marking: the correction is kept; elsewhere it fades over 0.5 s.
  const Eigen::Vector3d kept = p.correction();
  in.placed = true;
  p.update(in);
  EXPECT_EQ(p.correction(), kept);
  in.phase = Phase::kMark;
  p.update(in);
  EXPECT_EQ(p.correction(), kept);
  in.phase = Phase::kMove;
  for (int k = 0; k < 500; ++k) p.update(in);
  EXPECT_NEAR(p.correction().norm(), kept.norm() * std::exp(-1.0), 1e-9);
  p.reset();
  EXPECT_EQ(p.correction(), Eigen::Vector3d::Zero());
}

TEST(Perception, TracingCorrectsAcrossTheLineWhereThePersonBelievesItIs) {
  Scene sc;
  MotionParams m;
  Perception p;
  p.configure(m);
  p.start(0.0);
  PerceptionInput in = sc.at_start(Phase::kTrace);
  // The tip 3 mm across the line; the person believes the line 1 mm further that way.
  in.tip = in.reference + 0.003 * sc.across;
  in.drift = 1e-3 * sc.across_uv;
  p.update(in);
  // Seen error 2 mm, 1 mm beyond the dead band, corrected toward the line, then leaking.
  const double expected = (0.002 - m.visual_dead_band) * 1e-3 / m.visual_time_constant_s * std::exp(-1e-3);
  EXPECT_NEAR(p.correction().dot(-sc.across), expected, 1e-12);
  EXPECT_NEAR((p.correction() - p.correction().dot(sc.across) * sc.across).norm(), 0.0, 1e-15);
}

}  // namespace
}  // namespace avf::sim
