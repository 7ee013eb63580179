// Unit tests of the surgeon's plan (common/sim/src/plan.cpp): Tasks 1-3 as steps.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "avf/sim/plan.hpp"

namespace avf::sim {
namespace {

path::TaskDefinition task(int k) {
  return path::load_task(std::string(AVF_SOURCE_DIR) + "/configs/tasks/task" + std::to_string(k) + ".json");
}

const Eigen::Vector3d kStart(0.50, 0.0, 0.06);

std::vector<Step> plan_of(const path::TaskDefinition& t, const SurgeonParams& p = {}) {
  std::vector<Step> steps;
  plan_task(t, p, kStart, steps);
  return steps;
}

std::vector<Phase> phases(const std::vector<Step>& steps) {
  std::vector<Phase> out;
  for (const auto& s : steps) out.push_back(s.phase);
  return out;
}

double height(const path::TaskDefinition& t, const Eigen::Vector3d& p) { return (p - t.plane.origin).dot(t.plane.normal); }

TEST(Plan, Task1ApproachesTouchesDownTracesTheWholeCurveAndLifts) {
  const auto t = task(1);
  const auto steps = plan_of(t);
  ASSERT_EQ(phases(steps), (std::vector<Phase>{Phase::kMove, Phase::kTouchDown, Phase::kTrace, Phase::kMove}));
  EXPECT_EQ(steps[0].from, kStart);
  EXPECT_NEAR(height(t, steps[0].to), SurgeonParams{}.motion.hover_height, 1e-12);  // above the start
  EXPECT_LT((steps[1].to - t.path.position(0.0)).norm(), 1e-12);                 // down on it
  EXPECT_EQ(steps[2].s_from, 0.0);
  EXPECT_EQ(steps[2].s_to, t.path.length());
  for (const auto& s : steps) EXPECT_EQ(s.target, -1);
  // Minimum-jerk durations at the subject's speed (at least 0.3 s; touch-downs at half speed).
  const SurgeonParams p;
  const double speed = p.motion.move_speed * p.speed_scale();
  EXPECT_NEAR(steps[0].duration, std::max(0.3, (steps[0].to - steps[0].from).norm() / speed), 1e-12);
  EXPECT_NEAR(steps[1].duration, std::max(0.3, (steps[1].to - steps[1].from).norm() / (0.5 * speed)), 1e-12);
}

TEST(Plan, Task1ReverseTracesFromTheEnd) {
  const auto t = task(1);
  SurgeonParams p;
  p.motion.reverse = true;
  const auto steps = plan_of(t, p);
  ASSERT_EQ(steps.size(), 4u);
  EXPECT_EQ(steps[2].s_from, t.path.length());
  EXPECT_EQ(steps[2].s_to, 0.0);
}

TEST(Plan, Task2MarksEveryTargetOnceInOrderHoveringBetweenThem) {
  const auto t = task(2);
  const auto steps = plan_of(t);
  std::vector<int> marked;
  int hovers = 0;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Step& s = steps[i];
    EXPECT_FALSE(s.transit);  // no clutch in Task 2
    if (s.phase == Phase::kMark) {
      marked.push_back(s.target);
      ASSERT_GE(i, 1u);
      EXPECT_EQ(steps[i - 1].phase, Phase::kTouchDown);  // every mark after a touch-down on it
      EXPECT_EQ(steps[i - 1].target, s.target);
      EXPECT_EQ(s.to, t.targets[static_cast<std::size_t>(s.target)].centre);
    }
    if (s.phase == Phase::kHoverTrace) {
      ++hovers;
      // From the previous target to this one, along the curve.
      EXPECT_EQ(s.s_from, t.targets[static_cast<std::size_t>(s.target - 1)].s);
    }
  }
  std::vector<int> expected;
  for (std::size_t k = 0; k < t.targets.size(); ++k) expected.push_back(static_cast<int>(k));
  EXPECT_EQ(marked, expected);
  EXPECT_EQ(hovers, static_cast<int>(t.targets.size()) - 1);
  EXPECT_EQ(steps.back().phase, Phase::kMove);  // the final lift
}

TEST(Plan, Task3CoContractsBeforeEachTransitLiftsAboveTheCorridorAndRelaxesNearTheTarget) {
  const auto t = task(3);
  SurgeonParams p;
  const auto steps = plan_of(t, p);
  std::vector<int> marked;
  int transits = 0;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const Step& s = steps[i];
    if (s.phase == Phase::kMark) marked.push_back(s.target);
    if (s.phase != Phase::kCoContract) continue;
    ++transits;
    EXPECT_EQ(s.duration, p.muscle.clutch_lead_s);  // the clutch lead
    ASSERT_LT(i + 4, steps.size());
    // Lift, move over the target, touch down (relaxing near it), then mark it.
    EXPECT_EQ(steps[i + 1].phase, Phase::kMove);
    EXPECT_NEAR(height(t, steps[i + 1].to), p.motion.transit_height, 1e-9);
    EXPECT_FALSE(steps[i + 1].relax_near_end);
    EXPECT_EQ(steps[i + 2].phase, Phase::kMove);
    EXPECT_TRUE(steps[i + 2].relax_near_end);
    EXPECT_EQ(steps[i + 3].phase, Phase::kTouchDown);
    EXPECT_TRUE(steps[i + 3].transit);
    EXPECT_EQ(steps[i + 4].phase, Phase::kMark);
    EXPECT_FALSE(steps[i + 4].transit);
    for (int j = 0; j <= 3; ++j) EXPECT_TRUE(steps[i + static_cast<std::size_t>(j)].transit);
    EXPECT_EQ(steps[i + 4].target, s.target);
  }
  std::vector<int> expected;
  for (std::size_t k = 0; k < t.targets.size(); ++k) expected.push_back(static_cast<int>(k));
  EXPECT_EQ(marked, expected);  // once each: the transit's own mark is dropped
  EXPECT_EQ(transits, static_cast<int>(t.targets.size()) - 1);
}

TEST(Plan, TheAimedTargetIsThatOfMovesTouchDownsAndMarks) {
  Step s;
  s.target = 2;
  for (Phase ph : {Phase::kMove, Phase::kTouchDown, Phase::kMark}) {
    s.phase = ph;
    EXPECT_EQ(aimed_target(s), 2) << to_string(ph);
  }
  for (Phase ph : {Phase::kTrace, Phase::kHoverTrace, Phase::kCoContract}) {
    s.phase = ph;
    EXPECT_EQ(aimed_target(s), -1) << to_string(ph);
  }
  s.phase = Phase::kMove;
  s.target = -1;
  EXPECT_EQ(aimed_target(s), -1);
  EXPECT_STREQ(to_string(Phase::kHoverTrace), "hover");
}

}  // namespace
}  // namespace avf::sim
