// Unit tests of the simulated surgeon's model (avf::sim::SimulatedSurgeon): tremor
// spectrum, seeding, drift bounds, the impedance law, task plans, configuration errors.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "avf/sim/surgeon.hpp"

namespace avf::sim {
namespace {

path::TaskDefinition task(int k) {
  return path::load_task(std::string(AVF_SOURCE_DIR) + "/configs/tasks/task" + std::to_string(k) + ".json");
}

SurgeonParams subject(std::uint64_t seed, double skill = 0.5) {
  SurgeonParams p;
  p.seed = seed;
  p.skill = skill;
  return p;
}

// |DFT| at frequency f of x sampled at dt.
double dft_magnitude(const std::vector<double>& x, double dt, double f) {
  std::complex<double> acc = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    acc += x[k] * std::exp(std::complex<double>(0, -2 * std::numbers::pi * f * dt * static_cast<double>(k)));
  }
  return std::abs(acc);
}

TEST(Surgeon, TremorSpectrumPeaksInThePhysiologicalBandWithTheConfiguredRms) {
  SimulatedSurgeon s;
  s.configure(subject(3));
  const double dt = 1e-3;
  std::vector<double> x;
  for (int k = 0; k < 1000; ++k) s.step_tremor(dt);  // settle
  for (int k = 0; k < 20000; ++k) x.push_back(s.step_tremor(dt).x());
  double best_f = 0, best = 0;
  for (double f = 1.0; f <= 30.0; f += 0.25) {
    const double m = dft_magnitude(x, dt, f);
    if (m > best) best = m, best_f = f;
  }
  EXPECT_GE(best_f, 8.0);
  EXPECT_LE(best_f, 12.0);
  // The band carries most of the power: 8-12 Hz against 1-6 Hz and 14-30 Hz.
  double in = 0, out = 0;
  for (double f = 1.0; f <= 30.0; f += 0.25) {
    const double m = dft_magnitude(x, dt, f);
    ((f >= 8 && f <= 12) ? in : out) += m * m;
  }
  EXPECT_GT(in, 2 * out);
  double ss = 0;
  for (double v : x) ss += v * v;
  const double rms = std::sqrt(ss / static_cast<double>(x.size()));
  std::printf("tremor: peak %.2f Hz, rms %.3f mm (configured 0.300 mm)\n", best_f, 1e3 * rms);
  EXPECT_NEAR(rms, 0.3e-3, 0.06e-3);
}

TEST(Surgeon, DriftIsBoundedWithTheConfiguredSpread) {
  SimulatedSurgeon s;
  SurgeonParams p = subject(5);
  s.configure(p);
  double max = 0, ss = 0;
  const int n = 600000;  // 600 s at 1 kHz
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d d = s.step_drift(1e-3);
    max = std::max(max, d.norm());
    ss += d.x() * d.x();
  }
  const double sd = std::sqrt(ss / n);
  std::printf("drift: std %.3f mm (configured %.3f), max %.3f mm (clamp %.3f)\n", 1e3 * sd, 1e3 * p.drift.sigma,
              1e3 * max, 1e3 * p.drift.max_offset);
  EXPECT_LE(max, p.drift.max_offset + 1e-12);
  EXPECT_NEAR(sd, p.drift.sigma, 0.3 * p.drift.sigma);
}

TEST(Surgeon, SkillScalesTheNoise) {
  SimulatedSurgeon novice, expert;
  SurgeonParams pn = subject(5, 0.0), pe = subject(5, 1.0);
  pn.drift.max_offset = pe.drift.max_offset = 0.05;  // no clamping here
  novice.configure(pn);
  expert.configure(pe);
  double sn = 0, se = 0;
  for (int k = 0; k < 100000; ++k) {
    sn += novice.step_drift(1e-3).squaredNorm();
    se += expert.step_drift(1e-3).squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(sn / se), 1.5 / 0.5, 0.01);  // same seed: exactly the scale ratio
}

// Runs the surgeon for `n` ticks against a tool held still at the start (the plan then
// stays in its first move, but tremor, drift and muscle noise run); returns the forces.
std::vector<Eigen::Vector3d> run_open(const SurgeonParams& p, const path::TaskDefinition& t, int n) {
  SimulatedSurgeon s;
  s.configure(p);
  SurgeonInput in;
  in.tip_position = Eigen::Vector3d(0.50, 0.0, 0.06);
  SurgeonOutput out;
  s.start(t, in);
  std::vector<Eigen::Vector3d> forces;
  for (int k = 1; k <= n; ++k) {
    in.stamp_ns = std::int64_t{k} * 1'000'000;
    s.update(in, out);
    forces.push_back(out.force);
  }
  return forces;
}

TEST(Surgeon, TheSameSeedRepeatsExactlyAndAnotherSeedDiffers) {
  const auto t = task(1);
  const auto a = run_open(subject(11), t, 3000);
  const auto b = run_open(subject(11), t, 3000);
  const auto c = run_open(subject(12), t, 3000);
  double ab = 0, ac = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ab = std::max(ab, (a[k] - b[k]).norm());
    ac = std::max(ac, (a[k] - c[k]).norm());
  }
  EXPECT_EQ(ab, 0.0);
  EXPECT_GT(ac, 0.01);  // N
}

// The trial's simulated time (sim-operator's trial_sim_time_ms counter, run-sim-lab's
// progress line): 0 before a trial, the stamps' advance since its start, 0 after stop().
TEST(Surgeon, TrialTimeIsTheSimulatedTimeSinceTheStart) {
  SimulatedSurgeon s;
  s.configure(subject(3));
  SurgeonInput in;
  in.tip_position = Eigen::Vector3d(0.50, 0.0, 0.06);
  in.stamp_ns = 5'000'000'000;  // the simulation's clock did not start at the trial
  SurgeonOutput out;
  s.update(in, out);
  EXPECT_EQ(s.trial_time_s(), 0.0);
  const auto t = task(1);
  s.start(t, in);
  for (int k = 1; k <= 1500; ++k) {
    in.stamp_ns = 5'000'000'000 + std::int64_t{k} * 1'000'000;
    s.update(in, out);
  }
  EXPECT_GE(s.trial_time_s(), 1.499 - 1e-9);
  EXPECT_LE(s.trial_time_s(), 1.500 + 1e-9);
  s.stop(in);
  EXPECT_EQ(s.trial_time_s(), 0.0);
}

TEST(Surgeon, RestAtForgetsEverythingBeforeIt) {
  // What the simulated lab relies on after robot-driver put the robot back at its start
  // pose: rest_at() there, then a trial, gives what a fresh surgeon gives from there.
  const auto t1 = task(1), t2 = task(2);
  const Eigen::Vector3d pose(0.50, 0.0, 0.06);
  auto trial = [&](SimulatedSurgeon& s, std::int64_t t0, std::vector<double>& out) {
    SurgeonInput in;
    in.tip_position = pose;
    in.stamp_ns = t0;
    s.rest_at(in);
    SurgeonOutput o;
    for (int k = 1; k <= 300; ++k) {  // the settle time: holding still
      in.stamp_ns = t0 + std::int64_t{k} * 1'000'000;
      s.update(in, o);
    }
    s.start(t1, in);
    for (int k = 301; k <= 2300; ++k) {
      in.stamp_ns = t0 + std::int64_t{k} * 1'000'000;
      in.tip_position = pose + 0.3 * (o.intended - pose);  // a tool that follows a little
      in.tip_velocity = Eigen::Vector3d(1e-3 * std::sin(k * 0.01), 0.0, 0.0);
      s.update(in, o);
      for (int i = 0; i < 3; ++i) out.push_back(o.force(i));
      out.push_back(o.drive(0));
    }
  };
  SimulatedSurgeon used;
  used.configure(subject(5));
  {  // a task 2 trial that ends somewhere else, pressing, moving
    SurgeonInput in;
    in.tip_position = Eigen::Vector3d(0.47, 0.02, 0.05);
    SurgeonOutput o;
    used.start(t2, in);
    for (int k = 1; k <= 4000; ++k) {
      in.stamp_ns = std::int64_t{k} * 1'000'000;
      in.tip_position += Eigen::Vector3d(2e-6, -1e-6, 0.0);
      in.tip_velocity = Eigen::Vector3d(k < 3990 ? 2e-3 : 0.05, -1e-3, 0.0);  // ends with a jolt
      in.in_contact = k > 2000;
      in.contact_force = in.in_contact ? 1.5 : 0.0;
      used.update(in, o);
    }
  }
  SimulatedSurgeon fresh;
  fresh.configure(subject(5));
  std::vector<double> a, b;
  trial(used, 4'001'000'000, a);
  trial(fresh, 9'000'000'000, b);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0, moved = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    worst = std::max(worst, std::abs(a[k] - b[k]));
    moved = std::max(moved, std::abs(a[k]));
  }
  EXPECT_EQ(worst, 0.0);
  EXPECT_GT(moved, 0.5);  // N: the hand did push (not a vacuous comparison)
}

// Runs `ticks` updates of a Task 1 trial with the tool following the hand's reference
// exactly and `force` felt from the fixture; returns the last output.
SurgeonOutput follow(SimulatedSurgeon& s, const path::TaskDefinition& t, int ticks, const Eigen::Vector3d& force,
                     std::int64_t* stamp) {
  SurgeonInput in;
  SurgeonOutput out;
  in.stamp_ns = *stamp;
  in.tip_position = t.path.position(0.0) + 0.01 * t.plane.normal;
  s.start(t, in);
  for (int k = 0; k < ticks; ++k) {
    *stamp += 1'000'000;
    in.stamp_ns = *stamp;
    in.fixture_force = force;
    s.update(in, out);
    in.tip_position = out.reference;
  }
  return out;
}

TEST(Surgeon, TheDriftBelongsToThePlaceOnThePaper) {
  // Two runs of the same subject that reach the same arc length at different times see
  // the same drift there; another seed sees another.
  const auto t = task(1);
  SimulatedSurgeon a, b, c;
  a.configure(subject(5));
  b.configure(subject(5));
  c.configure(subject(6));
  std::int64_t sa = 0, sb = 0, sc = 0;
  follow(a, t, 10, Eigen::Vector3d::Zero(), &sa);
  follow(b, t, 2000, Eigen::Vector3d::Zero(), &sb);  // later in the trial, other noise draws
  follow(c, t, 10, Eigen::Vector3d::Zero(), &sc);
  double max_diff = 0, max_other = 0;
  for (double sp = 0; sp <= t.path.length(); sp += 0.005) {
    max_diff = std::max(max_diff, (a.drift_at(sp) - b.drift_at(sp)).norm());
    max_other = std::max(max_other, (a.drift_at(sp) - c.drift_at(sp)).norm());
  }
  std::printf("drift along the path: same subject differs by %.3g m at most, another subject by %.3f mm\n",
              max_diff, 1e3 * max_other);
  EXPECT_EQ(max_diff, 0.0);
  EXPECT_GT(max_other, 0.5e-3);
  // An Ornstein-Uhlenbeck process in arc length: per axis, steps h apart differ with an
  // rms of sigma * sqrt(2 (1 - exp(-h / L))) (0.39 mm for 1 mm, 1.2 mm, 18 mm).
  const double h = 0.001, L = 0.018, sigma = 1.2e-3;
  double ss = 0;
  int n = 0;
  for (double sp = 0; sp + h <= t.path.length(); sp += h, ++n) ss += (a.drift_at(sp + h) - a.drift_at(sp)).squaredNorm();
  const double rms = std::sqrt(ss / (2.0 * n));
  const double expected = sigma * std::sqrt(2 * (1 - std::exp(-h / L)));
  std::printf("drift step over 1 mm of path: rms %.3f mm per axis, expected %.3f mm\n", 1e3 * rms, 1e3 * expected);
  EXPECT_NEAR(rms, expected, 0.3 * expected);
}

TEST(Surgeon, FeltGuidanceTeachesWhereTheLineIsAndIsForgottenWithoutIt) {
  const auto t = task(1);
  SimulatedSurgeon free_hand, guided;
  free_hand.configure(subject(4));
  guided.configure(subject(4));
  std::int64_t s1 = 0, s2 = 0;
  // Near the curve's start the line runs along e_t; a 1 N push across it (in the plane).
  path::Frame f;
  t.path.evaluate(0.0, f);
  const Eigen::Vector3d across = t.plane.normal.cross(f.e_t).normalized();
  const Eigen::Vector2d a(across.dot(t.plane.u), across.dot(t.plane.v));
  const auto o_free = follow(free_hand, t, 1500, Eigen::Vector3d::Zero(), &s1);
  const auto o_guided = follow(guided, t, 1500, across, &s2);
  // Without a fixture the misjudgement is the drift (and no aiming error off a target).
  EXPECT_NEAR((o_free.misjudgement - o_free.drift).norm(), 0.0, 1e-15);
  const double before = std::abs(a.dot(o_free.misjudgement));
  const double after = std::abs(a.dot(o_guided.misjudgement));
  const double along_free = (o_free.misjudgement - a.dot(o_free.misjudgement) * a).norm();
  const double along_guided = (o_guided.misjudgement - a.dot(o_guided.misjudgement) * a).norm();
  std::printf("misjudgement across the line: %.3f mm free, %.3f mm after 1.5 s of felt guidance; along it %.3f / %.3f mm\n",
              1e3 * before, 1e3 * after, 1e3 * along_free, 1e3 * along_guided);
  ASSERT_GT(before, 0.05e-3);  // this subject does misjudge the start
  EXPECT_LT(after, 0.1 * before);
  EXPECT_NEAR(along_guided, along_free, 0.05e-3);  // the push says nothing about the line's direction
  // Once the push stops, the lesson fades over guidance_memory_s (3 s): 6 s later about
  // e^-2 of it is left (a little more: the felt force's low-pass keeps it "felt" briefly).
  const double learnt = (o_guided.misjudgement - o_guided.drift).norm();
  SurgeonInput in;
  SurgeonOutput out = o_guided;
  in.tip_position = out.reference;
  for (int k = 0; k < 6000; ++k) {
    s2 += 1'000'000;
    in.stamp_ns = s2;
    in.fixture_force.setZero();
    guided.update(in, out);
    in.tip_position = out.reference;
  }
  const double left = (out.misjudgement - out.drift).norm();
  std::printf("learnt %.3f mm, 6 s later %.3f mm left (e^-2 = %.3f)\n", 1e3 * learnt, 1e3 * left, std::exp(-2.0));
  EXPECT_LT(left, std::exp(-1.7) * learnt);
  EXPECT_GT(left, std::exp(-2.0) * learnt * 0.99);
}

TEST(Surgeon, HandForceFollowsTheImpedanceLaw) {
  SurgeonParams p = subject(1);
  p.hand.stiffness = 300;
  p.hand.damping = 10;
  p.hand.mass = 0.5;
  p.hand.accel_filter_s = 0;  // raw backward difference
  p.hand.cocontraction_stiffening = 0;
  SimulatedSurgeon s;
  s.configure(p);
  SurgeonInput in;
  SurgeonOutput out;
  const Eigen::Vector3d hold(0.5, 0.0, 0.06);
  in.stamp_ns = 0;
  in.tip_position = hold;  // idle: the hand holds the tool here
  s.update(in, out);
  EXPECT_NEAR(out.force.norm(), 0.0, 1e-12);
  // Displaced by (2, -1, 3) mm, moving at (0.01, 0, -0.02) m/s, from rest 1 ms earlier.
  in.stamp_ns = 1'000'000;
  in.tip_position = hold + Eigen::Vector3d(0.002, -0.001, 0.003);
  in.tip_velocity = Eigen::Vector3d(0.01, 0.0, -0.02);
  s.update(in, out);
  const Eigen::Vector3d a = in.tip_velocity / 1e-3;
  const Eigen::Vector3d expected = 300 * (hold - in.tip_position) + 10 * (Eigen::Vector3d::Zero() - in.tip_velocity) - 0.5 * a;
  EXPECT_LT((out.force - expected).norm(), 1e-9) << out.force.transpose() << " vs " << expected.transpose();
  // Saturated at max_force.
  in.stamp_ns = 2'000'000;
  in.tip_position = hold + Eigen::Vector3d(0.2, 0, 0);
  s.update(in, out);
  EXPECT_NEAR(out.force.norm(), p.hand.max_force, 1e-9);
  EXPECT_FALSE(out.pedal);
  EXPECT_EQ(out.phase, Phase::kIdle);
  EXPECT_NEAR(out.co_contraction, p.muscle.rest, 1e-12);
}

TEST(Surgeon, MuscleDriveIsLowAtRest) {
  SimulatedSurgeon s;
  s.configure(subject(2));
  SurgeonInput in;
  in.tip_position = Eigen::Vector3d(0.5, 0, 0.06);
  SurgeonOutput out;
  for (int k = 0; k < 2000; ++k) {
    in.stamp_ns = std::int64_t{k} * 1'000'000;
    s.update(in, out);
    EXPECT_LE(out.drive.maxCoeff(), 0.15);
    EXPECT_GE(out.drive.minCoeff(), 0.0);
  }
}

TEST(Surgeon, BadParametersAreRejectedByKey) {
  SurgeonParams p = subject(1);
  p.motion.mark_force_threshold = 3.0;  // above mark_force 2.0
  SimulatedSurgeon s;
  try {
    s.configure(p);
    FAIL() << "accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("mark_force_threshold"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace avf::sim
