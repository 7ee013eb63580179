// The simulated surgeon and the trial runner on the 1 kHz path allocate nothing (STYLE.md):
// counted around whole trials, after the start (which plans and so allocates).
// The only file of avf_sim_tests that includes the allocation counter.
#include <gtest/gtest.h>

#include "../support/alloc_counter.hpp"
#include "avf/sim/trial_runner.hpp"
#include "sim_test_plant.hpp"

namespace avf::sim {
namespace {

TEST(SimAllocation, TheSurgeonsUpdateAllocatesNothingThroughATrialOfEachTask) {
  for (int k = 1; k <= 3; ++k) {
    const auto t = testing::load_test_task(k);
    SurgeonParams p;
    p.seed = 3;
    p.pedal_on_path = true;
    SimulatedSurgeon s;
    s.configure(p);
    testing::PointPlant plant;
    plant.plane = t.plane;
    SurgeonOutput out;
    s.start(t, plant.sense());
    int ticks = 0;
    long allocations = 0;
    {
      test::AllocationCounter counter;
      for (; ticks < 90000 && !out.done; ++ticks) {
        SurgeonInput in = plant.sense();
        in.fixture_force = Eigen::Vector3d(0.4, -0.2, 0.0);  // felt guidance runs too
        s.update(in, out);
        plant.step(out.force);
      }
      allocations = counter.count();
    }
    EXPECT_TRUE(out.done) << "task " << k;
    EXPECT_EQ(s.marks().size(), t.targets.size()) << "task " << k;
    EXPECT_EQ(allocations, 0) << "task " << k << " over " << ticks << " ticks";
  }
}

TEST(SimAllocation, TheTrialRunnerAllocatesOnlyWhenATaskStarts) {
  OperatorParams p;
  p.reset_robot = false;
  TrialRunner runner;
  runner.configure(p, load_tasks(std::string(AVF_SOURCE_DIR) + "/configs/tasks"));
  testing::PointPlant plant;
  plant.plane = testing::load_test_task(1).plane;
  TrialTick tick;
  TrialTickOutput due;
  const TrialRequest request{true, 2, 5, 0.5};
  tick.state = plant.sense();
  tick.request = &request;
  runner.update(tick, due);  // the start: plans (allocates)
  plant.step(runner.output().force);
  tick.request = nullptr;
  const MvcPrompt prompt{1, true, 0.2, 0.5};  // a calibration during the trial
  long allocations = 0;
  int ticks = 0;
  {
    test::AllocationCounter counter;
    for (; ticks < 90000 && due.completed_task == 0; ++ticks) {
      tick.state = plant.sense();
      tick.prompt = ticks == 100 ? &prompt : nullptr;
      runner.update(tick, due);
      plant.step(runner.output().force);
    }
    allocations = counter.count();
  }
  EXPECT_EQ(due.completed_task, 2);
  EXPECT_EQ(allocations, 0) << "over " << ticks << " ticks";
}

}  // namespace
}  // namespace avf::sim
