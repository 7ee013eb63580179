// The stochastic parts of the simulated surgeon, all seeded: physiological tremor, the
// drift (where the person misplaces the line) and the per-target aiming error.
//
// Streams: the tremor draws from the subject's main stream (RandomStream), which the
// muscle noise shares (muscle.hpp), in tick order: one run repeats exactly only if the
// draws keep that order. The drift and the aiming errors come from streams of their own,
// seeded per (seed, task) and per (seed, task, target), so that the same subject
// misjudges the same place and the same target alike in both conditions, however many
// ticks each trial took to get there.
//
// Real-time: step(), at(), follow() and blend() allocate nothing and never throw;
// Drift::draw() and AimError::choose() (at a trial's start or a step change) seed a
// generator and Drift::draw() sizes its table.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <vector>

#include "avf/sim/params.hpp"

namespace avf::sim {

// One seeded std::mt19937_64 with its standard normal distribution (which keeps the
// second value of each pair it draws: the distribution is part of the stream's state).
class RandomStream {
 public:
  explicit RandomStream(std::uint64_t seed = 1) : rng_(seed) {}
  void seed(std::uint64_t seed) {
    rng_.seed(seed);
    normal_.reset();
  }
  double normal() { return normal_(rng_); }
  // Uniform in [lo, hi) (a stateless draw from the generator).
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// The seed of a stream `salt` of subject `seed` (golden-ratio spread of the salt).
inline std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t salt) {
  return seed ^ (salt * 0x9E3779B97F4A7C15ULL);
}

// Physiological tremor: per axis a resonant 2nd-order process driven by white noise,
//   x'' + 2 zeta w x' + w^2 x = w^2 sqrt(q) xi(t),  w = 2 pi frequency_hz,
// whose stationary variance q w / (4 zeta) is the configured rms squared.
class Tremor {
 public:
  // noise_scale: SurgeonParams::noise_scale() (1.5 - skill).
  void configure(const TremorParams& params, double noise_scale);
  void reset();  // at rest: no offset, no velocity
  // Advances by dt [s] (three draws from `stream`, also at dt = 0); returns the offset [m].
  const Eigen::Vector3d& step(double dt, RandomStream& stream);
  const Eigen::Vector3d& offset() const { return x_; }

 private:
  TremorParams p_;
  double noise_scale_ = 1.0;
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
};

// One exact Ornstein-Uhlenbeck step of the 2-D drift `d` over a distance ds along the
// path, clamped to max_offset so it never wanders off.
void ou_step(Eigen::Vector2d& d, double ds, const DriftParams& p, double noise_scale, RandomStream& stream);

// The drift (u, v) in the drawing plane as a function of the arc length: an
// Ornstein-Uhlenbeck process along the path tabulated every kStep from a margin before
// its start to a margin after its end, drawn per (seed, task).
class Drift {
 public:
  static constexpr double kStep = 5e-4;    // arc-length step of the table [m]
  static constexpr double kMargin = 0.05;  // the table's reach beyond the path's ends [m]

  void configure(const DriftParams& params, double noise_scale);
  // Draws the table for a path of `path_length` [m] of `task`; the current drift is then
  // the table's last value. Allocates.
  void draw(std::uint64_t seed, int task, double path_length);
  // The drift at arc length s (linear between table points, the ends held) [m];
  // zero before the first draw().
  Eigen::Vector2d at(double s) const;
  // The person works at arc length s now: the current drift is at(s).
  void follow(double s) { current_ = at(s); }
  // A free Ornstein-Uhlenbeck step of the current drift over ds [m] from `stream` (the
  // process on its own, for tests).
  const Eigen::Vector2d& step(double ds, RandomStream& stream);
  void reset() { current_.setZero(); }  // the table is kept
  const Eigen::Vector2d& current() const { return current_; }

 private:
  DriftParams p_;
  double noise_scale_ = 1.0;
  Eigen::Vector2d current_ = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> table_;
  double s0_ = 0;  // arc length of table_[0]
};

// The aiming error (u, v): per target a fresh draw from the target's own stream, blended
// in (never a jump) with a 0.2 s time constant; none off a target.
class AimError {
 public:
  // sd: aim_error_sd * noise_scale [m].
  void configure(double sd) { sd_ = sd; }
  void reset() { aim_.setZero(); }  // at rest (the target chosen is kept)
  void forget_target() { aim_for_ = -1; }  // a new trial: the next target is drawn afresh
  // The person now aims at `target` of `task` (-1: at none): a new target draws its
  // error, none aims at zero.
  void choose(std::uint64_t seed, int task, int target);
  void blend(double dt);
  const Eigen::Vector2d& value() const { return aim_; }
  const Eigen::Vector2d& target_error() const { return aim_target_; }

 private:
  double sd_ = 0;
  Eigen::Vector2d aim_ = Eigen::Vector2d::Zero();         // in use, blended
  Eigen::Vector2d aim_target_ = Eigen::Vector2d::Zero();  // ... toward this one
  int aim_for_ = -1;                                      // the target aim_target_ was drawn for
};

}  // namespace avf::sim
