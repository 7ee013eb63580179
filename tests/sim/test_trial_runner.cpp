// Unit tests of sim-operator's trial logic without DDS (common/sim/src/trial_runner.cpp):
// the trial runner's reset, settle, MVC override and publishing schedule, and the two
// waits of the main thread (the reset's answer, the trial stop's retries).
#include <gtest/gtest.h>

#include <tuple>

#include <cmath>
#include <vector>

#include "avf/sim/trial_runner.hpp"
#include "sim_test_plant.hpp"

namespace avf::sim {
namespace {

using testing::PointPlant;

constexpr std::int64_t kSecond = 1'000'000'000;

std::array<path::TaskDefinition, 3> tasks() {
  return load_tasks(std::string(AVF_SOURCE_DIR) + "/configs/tasks");
}

OperatorParams params(bool reset_robot = true) {
  OperatorParams p;
  p.reset_robot = reset_robot;
  p.surgeon.pedal_on_path = true;  // as configs/sim-operator.json
  return p;
}

// The runner against the point plant, one RobotState per millisecond.
struct Rig {
  TrialRunner runner;
  PointPlant plant;
  TrialTick tick;
  TrialTickOutput out;
  std::uint32_t pose_resets = 0;
  const Eigen::Vector3d start_pose = Eigen::Vector3d(0.50, 0.0, 0.06);

  explicit Rig(const OperatorParams& p, std::int64_t t0_ns = 0) {
    runner.configure(p, tasks());
    plant.plane = load_tasks(std::string(AVF_SOURCE_DIR) + "/configs/tasks")[0].plane;
    plant.stamp_ns = t0_ns;
  }
  // robot-driver puts the robot back at its start pose.
  void reset_robot() {
    plant.x = start_pose;
    plant.v.setZero();
    ++pose_resets;
  }
  const TrialTickOutput& step(const TrialRequest* request = nullptr, const MvcPrompt* prompt = nullptr,
                              bool reset_failed = false) {
    tick.state = plant.sense();
    tick.pose_resets = pose_resets;
    tick.request = request;
    tick.prompt = prompt;
    tick.reset_failed = reset_failed;
    runner.update(tick, out);
    plant.step(runner.output().force);
    return out;
  }
};

const TrialRequest kTask1{true, 1, 4, 0.5};

TEST(TrialRunner, WithResetTheTaskStartsSettleSecondsOfSimulatedTimeAfterTheReset) {
  OperatorParams p = params();
  Rig rig(p);
  for (int k = 0; k < 100; ++k) rig.step();
  EXPECT_TRUE(rig.step(&kTask1).reset_wanted);  // asks robot-driver on the request's tick
  EXPECT_EQ(rig.runner.starting(), TrialRunner::Start::kAwaitReset);
  for (int k = 0; k < 500; ++k) EXPECT_FALSE(rig.step().reset_wanted);  // once only; waiting
  EXPECT_EQ(rig.runner.starting(), TrialRunner::Start::kAwaitReset);
  EXPECT_FALSE(rig.runner.surgeon().running());
  rig.reset_robot();
  const std::int64_t reset_seen_ns = rig.plant.stamp_ns;
  rig.step();
  EXPECT_EQ(rig.runner.starting(), TrialRunner::Start::kSettle);
  while (!rig.runner.surgeon().running()) {
    ASSERT_LT(rig.plant.stamp_ns, reset_seen_ns + 2 * kSecond);
    rig.step();
  }
  // Started on the tick stamped reset + settle_s (the step just taken).
  EXPECT_EQ(rig.plant.stamp_ns - 1'000'000, reset_seen_ns + static_cast<std::int64_t>(p.settle_s * 1e9));
  EXPECT_EQ(rig.runner.starting(), TrialRunner::Start::kNone);
}

TEST(TrialRunner, WithoutAnAnswerToTheResetTheTaskStartsWhereTheToolIs) {
  Rig rig(params());
  rig.step(&kTask1, nullptr, true);  // a failure on the request's own tick belongs to an older reset
  EXPECT_EQ(rig.runner.starting(), TrialRunner::Start::kAwaitReset);
  rig.step();
  EXPECT_FALSE(rig.runner.surgeon().running());
  rig.step(nullptr, nullptr, true);
  EXPECT_TRUE(rig.runner.surgeon().running());
  EXPECT_EQ(rig.runner.starting(), TrialRunner::Start::kNone);
}

TEST(TrialRunner, WithoutResetTheTaskStartsOnTheRequestsTickAndAStopStopsIt) {
  Rig rig(params(false));
  EXPECT_FALSE(rig.step(&kTask1).reset_wanted);
  EXPECT_TRUE(rig.runner.surgeon().running());
  for (int k = 0; k < 1000; ++k) rig.step();
  const TrialRequest stop{false, 1, 4, 0.5};
  rig.step(&stop);
  EXPECT_FALSE(rig.runner.surgeon().running());
  EXPECT_FALSE(rig.runner.output().pedal);
  // An active request while one runs changes nothing; a task out of 1..3 starts nothing.
  const TrialRequest bad{true, 7, 4, 0.5};
  rig.step(&bad);
  EXPECT_FALSE(rig.runner.surgeon().running());
}

// The prompt of a recording without lead-in whose end is never heard (an estimator that
// died): the recording plus 1.5 s of simulated time, as the contraction lasted when it
// was sim-operator's own reading of vfctl's command.
TEST(TrialRunner, TheMvcContractionLastsTheRecordingPlusOneAndAHalfSecondsOfSimulatedTime) {
  Rig rig(params());
  rig.step();
  const std::int64_t t0 = rig.plant.stamp_ns;
  const MvcPrompt prompt{42, true, 0.0, 2.0};
  rig.step(nullptr, &prompt);
  int full = 1;
  EXPECT_EQ(rig.runner.output().drive, DriveVector::Ones());
  EXPECT_EQ(rig.runner.output().co_contraction, 1.0);
  while (rig.runner.output().co_contraction == 1.0) {
    rig.step();
    ++full;
    ASSERT_LT(full, 10000);
  }
  --full;  // the last step was relaxed
  EXPECT_EQ(full, 3500);  // stamps t0 .. t0 + 3.499 s
  EXPECT_LT(rig.runner.output().drive.maxCoeff(), 0.2);
  EXPECT_EQ(rig.plant.stamp_ns - 1'000'000, t0 + std::int64_t{3500} * 1'000'000);
}

// Counts the fully contracted ticks from now on (the current one included), stepping
// with `at(k)` as the prompt of tick k, until the drive relaxes.
template <class At>
int contracted_ticks(Rig& rig, At at) {
  int k = 0;
  for (; k < 20000; ++k) {
    rig.step(nullptr, at(k));
    if (rig.runner.output().co_contraction != 1.0) return k;
  }
  return k;
}

TEST(TrialRunner, TheMvcContractionRunsFromThePromptsTickUntilTheRecordingEnds) {
  Rig rig(params());
  for (int k = 0; k < 10; ++k) rig.step();
  EXPECT_LT(rig.runner.output().co_contraction, 0.2);
  const MvcPrompt prompt{7, true, 0.5, 2.0}, ended{7, false, 0.5, 2.0};
  // intent-estimator's end of the recording arrives 2.6 s later: the contraction ends there,
  // on that tick, and not at the bound (0.5 + 2 + 1.5 s).
  const int full = contracted_ticks(rig, [&](int k) { return k == 0 ? &prompt : k == 2600 ? &ended : nullptr; });
  EXPECT_EQ(full, 2600);
  EXPECT_LT(rig.runner.output().drive.maxCoeff(), 0.2);
}

TEST(TrialRunner, WithoutItsEndTheContractionStopsLeadInWindowAndOverrunAfterThePrompt) {
  Rig rig(params());
  rig.step();
  const MvcPrompt prompt{7, true, 0.5, 2.0};
  const int full = contracted_ticks(rig, [&](int k) { return k == 0 ? &prompt : nullptr; });
  EXPECT_EQ(full, static_cast<int>(std::lround((0.5 + 2.0 + TrialRunner::kMvcOverrun_s) * 1000)));
}

TEST(TrialRunner, APromptTakenAgainActsOnceAndARestPromptRelaxes) {
  Rig rig(params());
  rig.step();
  const MvcPrompt first{7, true, 0.0, 1.0}, second{8, true, 0.0, 1.0}, rest{9, false, 0.5, 1.0};
  // The same prompt again 1 s later (a repeated delivery) does not restart the bound ...
  int full = contracted_ticks(rig, [&](int k) { return k == 0 || k == 1000 ? &first : nullptr; });
  EXPECT_EQ(full, 2500);
  // ... a new recording's does; a rest recording's prompt relaxes at once.
  full = contracted_ticks(rig, [&](int k) { return k == 0 ? &second : k == 300 ? &rest : nullptr; });
  EXPECT_EQ(full, 300);
}

TEST(TrialRunner, DriveEveryDrivePeriodPedalOnChangeAndEveryPedalPeriodOfSimulatedTime) {
  OperatorParams p = params(false);
  Rig rig(p);
  std::vector<int> drive_ticks, pedal_ticks;
  bool pedal = false;
  int pedal_changes = 0;
  for (int k = 0; k < 12000; ++k) {
    const auto& due = rig.step(k == 10 ? &kTask1 : nullptr);
    if (due.drive_due) drive_ticks.push_back(k);
    if (due.pedal_due) pedal_ticks.push_back(k);
    if (rig.runner.output().pedal != pedal) {
      EXPECT_TRUE(due.pedal_due) << "pedal change at tick " << k << " not published";
      pedal = rig.runner.output().pedal;
      ++pedal_changes;
    }
  }
  ASSERT_GE(drive_ticks.size(), 2u);
  EXPECT_EQ(drive_ticks[0], 0);  // the first RobotState
  for (std::size_t i = 1; i < drive_ticks.size(); ++i) EXPECT_EQ(drive_ticks[i] - drive_ticks[i - 1], 5);
  EXPECT_EQ(pedal_ticks[0], 0);
  for (std::size_t i = 1; i < pedal_ticks.size(); ++i) EXPECT_LE(pedal_ticks[i] - pedal_ticks[i - 1], 50);
  EXPECT_GE(pedal_changes, 1);  // pressed once the tool reached the path
  EXPECT_EQ(rig.runner.ticks(), 12000u);
}

TEST(TrialRunner, ACompletedTaskIsReportedOnceAndTheHandGoesIdle) {
  Rig rig(params(false));
  rig.step(&kTask1);
  int completed = 0, at = -1;
  for (int k = 0; k < 120000 && completed == 0; ++k) {
    const auto& due = rig.step();
    if (due.completed_task != 0) {
      completed = due.completed_task;
      at = k;
      EXPECT_GT(due.completed_duration_s, 5.0);
      EXPECT_EQ(due.completed_marks, 0);  // Task 1 has no targets
    }
  }
  ASSERT_EQ(completed, 1) << "task 1 not completed in 120 s";
  EXPECT_GT(at, 0);
  EXPECT_FALSE(rig.runner.current().active);
  for (int k = 0; k < 1000; ++k) EXPECT_EQ(rig.step().completed_task, 0);
  EXPECT_FALSE(rig.runner.surgeon().running());
  EXPECT_FALSE(rig.runner.output().pedal);
}

TEST(TrialRunner, FromAResetATrialDoesNotDependOnWhenItsRequestArrived) {
  // The same subject and task, requested after 0.3 s and after 2.2 s of other motion,
  // in runs with different clocks: from the reset on, the hand forces agree exactly.
  auto run = [](int wait_ticks, std::int64_t t0) {
    Rig rig(params(), t0);
    for (int k = 0; k < wait_ticks; ++k) {
      rig.plant.v = Eigen::Vector3d(0.01 * std::sin(0.01 * k), 0.0, 0.0);  // moved about by someone
      rig.step();
    }
    const TrialRequest task3{true, 3, 2, 0.5};
    rig.step(&task3);
    for (int k = 0; k < 37; ++k) rig.step();  // robot-driver takes a while to answer
    rig.reset_robot();
    std::vector<double> forces;
    for (int k = 0; k < 6000; ++k) {
      rig.step();
      for (int i = 0; i < 3; ++i) forces.push_back(rig.runner.output().force[i]);
      forces.push_back(rig.runner.output().drive[3]);
    }
    return forces;
  };
  const auto a = run(300, 0), b = run(2200, 17 * kSecond);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0, largest = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, std::abs(a[i] - b[i]));
    largest = std::max(largest, std::abs(a[i]));
  }
  EXPECT_EQ(worst, 0.0);
  EXPECT_GT(largest, 0.5);  // the hand did push
}

// Issue 15 (a fault matrix cell): robot-driver restarted by the supervisor in the middle
// of a trial sends stamps from 0 again. The runner's plan, pedal and drive periods ran on
// the old stamps and stood still until the new clock caught up with the old one (here
// 43 s). With the stamps continued, a trial with the restart is the trial without it.
TEST(TrialRunner, ARestartedDriversClockDoesNotHoldTheTrialUp) {
  auto run = [](bool restart) {
    Rig rig(params(false), 40 * kSecond);  // the driver had run 40 s before the trial
    rig.step(&kTask1);
    int completed_at = -1, drives = 0;
    double duration = 0;
    for (int k = 0; k < 120000 && completed_at < 0; ++k) {
      if (restart && k == 3000) rig.plant.stamp_ns = 0;  // the new driver's clock
      const auto& due = rig.step();
      drives += due.drive_due ? 1 : 0;
      if (due.completed_task != 0) {
        completed_at = k;
        duration = due.completed_duration_s;
      }
    }
    return std::make_tuple(completed_at, duration, drives, rig.runner.clock_restarts());
  };
  const auto [at_plain, duration_plain, drives_plain, restarts_plain] = run(false);
  const auto [at, duration, drives, restarts] = run(true);
  ASSERT_GT(at_plain, 3000) << "task 1 must still run at the restart";
  EXPECT_EQ(restarts_plain, 0u);
  EXPECT_EQ(restarts, 1u);
  EXPECT_EQ(at, at_plain);
  EXPECT_EQ(duration, duration_plain);
  EXPECT_EQ(drives, drives_plain);  // the drive kept its period through the restart
}

TEST(ResetWait, FallsBackAfterTheTimeoutOrOnARefusal) {
  ResetWait w;
  w.configure(3.0);
  EXPECT_EQ(w.poll(0, false, false), ResetWait::Result::kIdle);
  w.begin(10 * kSecond);
  EXPECT_EQ(w.poll(10 * kSecond, false, false), ResetWait::Result::kWaiting);
  EXPECT_EQ(w.poll(13 * kSecond - 1, false, false), ResetWait::Result::kWaiting);
  EXPECT_EQ(w.poll(13 * kSecond, false, false), ResetWait::Result::kTimedOut);
  EXPECT_FALSE(w.waiting());
  EXPECT_EQ(w.poll(14 * kSecond, false, false), ResetWait::Result::kIdle);
  w.begin(20 * kSecond);
  EXPECT_EQ(w.poll(21 * kSecond, true, true), ResetWait::Result::kReset);
  w.begin(30 * kSecond);
  EXPECT_EQ(w.poll(30 * kSecond, true, false), ResetWait::Result::kRefused);
}

TEST(FaultReset, AsksAtOnceThenEveryPeriodOnlyInAFaultBetweenTrials) {
  FaultReset r;
  r.configure(2.0);
  EXPECT_FALSE(r.due(1 * kSecond, false, false, false));  // no FAULT
  EXPECT_FALSE(r.due(1 * kSecond, true, true, false));    // a trial runs (the logger aborts it first)
  EXPECT_FALSE(r.due(1 * kSecond, true, false, true));    // a trial's own reset is awaited
  EXPECT_TRUE(r.due(1 * kSecond, true, false, false));    // at once
  EXPECT_FALSE(r.take_report(false));                     // no answer yet
  EXPECT_TRUE(r.take_report(true));                       // the answer, reported once
  EXPECT_FALSE(r.take_report(true));
  EXPECT_FALSE(r.due(3 * kSecond, true, false, false));   // refused: asked again only after 2 s
  EXPECT_TRUE(r.due(3 * kSecond + 1, true, false, false));
  EXPECT_TRUE(r.take_report(true));                       // the second request's answer
  EXPECT_FALSE(r.due(10 * kSecond, false, false, false)); // the FAULT cleared
}

// Polls a stop retry every 5 ms (the service's loop) from t = 0 until it ends or `until`;
// the times it sent at [s] and how it ended.
struct RetryRun {
  std::vector<double> sends;
  StopRetry::Action end = StopRetry::Action::kIdle;
};
RetryRun poll_retry(StopRetry& r, double until_s, double answer_at_s = -1, double trial_changes_at_s = -1,
                    std::uint32_t trial = 7) {
  RetryRun out;
  r.begin(0, trial);
  for (std::int64_t now = 0; now <= static_cast<std::int64_t>(until_s * 1e9); now += 5'000'000) {
    const double t = 1e-9 * static_cast<double>(now);
    const bool answered = answer_at_s >= 0 && t >= answer_at_s;
    const std::uint32_t session = trial_changes_at_s >= 0 && t >= trial_changes_at_s ? trial + 1 : trial;
    const auto a = r.poll(now, answered, session);
    if (a == StopRetry::Action::kSend) out.sends.push_back(t);
    if (a == StopRetry::Action::kAnswered || a == StopRetry::Action::kMovedOn || a == StopRetry::Action::kGaveUp) {
      out.end = a;
      break;
    }
  }
  return out;
}

TEST(StopRetry, SendsEveryRetryPeriodTenTimesThenGivesUp) {
  StopRetry r;
  r.configure(2.0);
  const auto run = poll_retry(r, 60.0);
  ASSERT_EQ(run.sends.size(), 10u);
  for (std::size_t i = 0; i < run.sends.size(); ++i) EXPECT_NEAR(run.sends[i], 2.0 * static_cast<double>(i), 1e-9);
  EXPECT_EQ(run.end, StopRetry::Action::kGaveUp);
  EXPECT_FALSE(r.active());
  EXPECT_EQ(r.poll(61 * kSecond, false, 7), StopRetry::Action::kIdle);
}

TEST(StopRetry, StopsOnTheAnswer) {
  StopRetry r;
  r.configure(2.0);
  const auto run = poll_retry(r, 60.0, 4.5);
  EXPECT_EQ(run.sends, (std::vector<double>{0.0, 2.0, 4.0}));
  EXPECT_EQ(run.end, StopRetry::Action::kAnswered);
}

TEST(StopRetry, StopsWhenTheSessionMovedOnButOnlyAfterTheFirstSend) {
  StopRetry r;
  r.configure(2.0);
  auto run = poll_retry(r, 60.0, -1, 3.0);
  EXPECT_EQ(run.sends, (std::vector<double>{0.0, 2.0}));
  EXPECT_EQ(run.end, StopRetry::Action::kMovedOn);
  // Another trial already active when the stop begins: still sent once (the session
  // state may lag behind the completion), then given up.
  run = poll_retry(r, 60.0, -1, 0.0);
  EXPECT_EQ(run.sends, (std::vector<double>{0.0}));
  EXPECT_EQ(run.end, StopRetry::Action::kMovedOn);
  // The trial not known (autostart: 0): only the answer or the count ends it.
  run = poll_retry(r, 60.0, -1, 1.0, 0);
  EXPECT_EQ(run.sends.size(), 10u);
  EXPECT_EQ(run.end, StopRetry::Action::kGaveUp);
}

TEST(PedalFillIn, DueOncePeriodPassedSinceTheLastPedalWritten) {
  EXPECT_FALSE(pedal_fill_in_due(149, 100, 50));
  EXPECT_TRUE(pedal_fill_in_due(150, 100, 50));
}

}  // namespace
}  // namespace avf::sim
