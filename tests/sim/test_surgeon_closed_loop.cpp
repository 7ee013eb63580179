// The simulated surgeon against the robot-driver tick and the simulation plant, without
// DDS (surgeon_loop.hpp): Tasks 1-3, free motion (f_ve = 0) and with the virtual fixture.
// Figures are printed (docs/sim-operator.md quotes them) and bounded.
#include <gtest/gtest.h>

#include <cstdio>

#include "surgeon_loop.hpp"

namespace avf::sim {
namespace {

using testing::run_trial;
using testing::task;

SurgeonParams subject(std::uint64_t seed, double skill = 0.5) {
  SurgeonParams p;
  p.seed = seed;
  p.skill = skill;
  p.pedal_on_path = true;  // as sim-operator runs it (configs/sim-operator.json)
  return p;
}

void print(const char* what, const testing::LoopResult& r) {
  std::printf("%s: done %d in %.2f s, tracking error mean %.3f mm, median %.3f mm, p90 %.3f mm, max %.3f mm, "
              "contact %.1f%% of %zu trace ticks, max hand force %.2f N, max f_ve %.2f N\n",
              what, r.done ? 1 : 0, r.duration_s, 1e3 * r.mean(), 1e3 * r.percentile(0.5), 1e3 * r.percentile(0.9),
              1e3 * r.max(), r.trace_ticks ? 100.0 * static_cast<double>(r.trace_contact_ticks) / static_cast<double>(r.trace_ticks) : 0.0,
              r.trace_ticks, r.max_hand_force, r.max_fixture_force);
  for (const auto& m : r.marks) {
    std::printf("  mark target %d at %.2f s: in-plane %.3f mm, binormal %+.3f mm%s\n", m.target + 1, m.t,
                1e3 * m.in_plane_error, 1e3 * m.binormal_error, m.given_up ? " (given up)" : "");
  }
  for (std::size_t i = 0; i < r.transits.size(); ++i) {
    const auto& t = r.transits[i];
    std::printf("  transit %zu: drive at lift %.3f (min channel %.3f), at touch-down %.3f (max channel %.3f), clutch opened %d\n",
                i + 1, t.co_contraction_at_lift, t.min_channel_at_lift, t.co_contraction_at_touch,
                t.max_channel_at_touch, t.clutch_opened ? 1 : 0);
  }
}

double contact_fraction(const testing::LoopResult& r) {
  return r.trace_ticks ? static_cast<double>(r.trace_contact_ticks) / static_cast<double>(r.trace_ticks) : 0.0;
}

TEST(SurgeonClosedLoop, Task1FreeMotionHasMillimetreErrorsAndTheFixtureReducesThem) {
  const auto t1 = task(1);
  const auto free_run = run_trial(t1, subject(7), false);
  print("task 1 free", free_run);
  ASSERT_TRUE(free_run.done);
  EXPECT_GT(free_run.duration_s, 10.0);
  EXPECT_LT(free_run.duration_s, 90.0);
  EXPECT_GT(free_run.mean(), 0.5e-3);  // the surgeon is not perfect...
  EXPECT_LT(free_run.mean(), 6e-3);    // ... but traces the curve
  EXPECT_LT(free_run.max(), 15e-3);
  EXPECT_GT(contact_fraction(free_run), 0.9);
  EXPECT_EQ(free_run.missed, 0u);

  const auto vf_run = run_trial(t1, subject(7), true);
  print("task 1 vf", vf_run);
  ASSERT_TRUE(vf_run.done);
  EXPECT_GT(contact_fraction(vf_run), 0.9);
  EXPECT_LT(vf_run.mean(), free_run.mean());  // the paper's claim (Task 1: -27.7 %)
  std::printf("task 1: fixture changes the mean tracking error by %+.1f %%\n",
              100.0 * (vf_run.mean() - free_run.mean()) / free_run.mean());
}

TEST(SurgeonClosedLoop, Task2MarksLandNearTheTargetCentres) {
  const auto t2 = task(2);
  for (bool vf : {false, true}) {
    const auto r = run_trial(t2, subject(7), vf);
    print(vf ? "task 2 vf" : "task 2 free", r);
    ASSERT_TRUE(r.done);
    ASSERT_EQ(r.marks.size(), t2.targets.size());
    for (std::size_t k = 0; k < r.marks.size(); ++k) {
      EXPECT_EQ(r.marks[k].target, static_cast<int>(k));  // in the task's (clockwise) order
      EXPECT_FALSE(r.marks[k].given_up);
      EXPECT_LT(r.marks[k].in_plane_error, 5e-3);
    }
    const double mean_b = r.mean_abs_binormal();
    std::printf("task 2 %s: mean |binormal error| %.3f mm\n", vf ? "vf" : "free", 1e3 * mean_b);
    EXPECT_LT(mean_b, 3e-3);
    EXPECT_GT(mean_b, 0.05e-3);
  }
}

TEST(SurgeonClosedLoop, Task3CoContractsBeforeEachTransitAndRelaxesNearThePath) {
  const auto t3 = task(3);
  for (bool vf : {false, true}) {
    const auto r = run_trial(t3, subject(7), vf);
    print(vf ? "task 3 vf" : "task 3 free", r);
    ASSERT_TRUE(r.done);
    EXPECT_EQ(r.marks.size(), t3.targets.size());
    ASSERT_EQ(r.transits.size(), t3.targets.size() - 1);
    for (const auto& t : r.transits) {
      EXPECT_GE(t.co_contraction_at_lift, 0.6);  // above the clutch threshold when the tip leaves the paper
      EXPECT_GE(t.min_channel_at_lift, 0.5);     // on every channel
      EXPECT_LE(t.co_contraction_at_touch, 0.15);  // relaxed when back on the path
      EXPECT_LE(t.max_channel_at_touch, 0.3);
      if (vf) {
        EXPECT_TRUE(t.clutch_opened);  // the fixture saw the clutch open
      }
    }
    EXPECT_GT(contact_fraction(r), 0.9);
  }
}

// The paper's objective results as paired comparisons over four seeded subjects: the
// tracking error in Tasks 1 and 3 and the binormal target error in Task 2 are lower with
// the fixture on average and for at least three of the four (the same subject, the same
// misjudgement of each place on the paper in both conditions: what differs is the fixture).
// Scored as experiment-logger scores the lab's trials (logger::compute_trial_metrics on the
// same per-tick samples): tracking error over every contact sample, marks from presses.
TEST(SurgeonClosedLoop, TheFixtureLowersEveryTasksErrorOverFourSubjects) {
  for (int k : {1, 2, 3}) {
    const auto def = task(k);
    double sum_free = 0, sum_vf = 0;
    int lower = 0;
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const auto f = run_trial(def, subject(seed), false);
      const auto v = run_trial(def, subject(seed), true);
      ASSERT_TRUE(f.done && v.done) << "task " << k << " seed " << seed;
      if (k != 1) {
        // Every target pressed once, and no hovering stall on the way (a free Task 2
        // trial once took 60-93 s: the tool lagged in the air and nobody pushed it on).
        EXPECT_EQ(f.logged.marks.size(), def.targets.size()) << "task " << k << " seed " << seed;
        EXPECT_EQ(v.logged.marks.size(), def.targets.size()) << "task " << k << " seed " << seed;
        EXPECT_LT(f.duration_s, 60.0) << "task " << k << " seed " << seed;
      }
      const double ef = k == 2 ? f.logged.target_error_b_abs.mean : f.logged.tracking_error.mean;
      const double ev = k == 2 ? v.logged.target_error_b_abs.mean : v.logged.tracking_error.mean;
      std::printf("task %d seed %llu: free %.3f mm, vf %.3f mm (%+.0f %%)\n", k,
                  static_cast<unsigned long long>(seed), 1e3 * ef, 1e3 * ev, 100 * (ev - ef) / ef);
      sum_free += ef;
      sum_vf += ev;
      lower += ev < ef;
    }
    std::printf("task %d: mean free %.3f mm, vf %.3f mm (%+.1f %%), vf lower for %d of 4\n", k, 1e3 * sum_free / 4,
                1e3 * sum_vf / 4, 100 * (sum_vf - sum_free) / sum_free, lower);
    EXPECT_LT(sum_vf, sum_free) << "task " << k;
    EXPECT_GE(lower, 3) << "task " << k;
  }
}

}  // namespace
}  // namespace avf::sim
