// The simulated surgeon's parameters, one struct per part (hand and motion: motion.hpp,
// tremor and drift: noise.hpp, muscles: muscle.hpp), declared once with their units and
// bounds (SurgeonParams::declare) and cross-checked by validate().
#pragma once

#include <cstdint>
#include <vector>

#include "avf/core/config.hpp"

namespace avf::sim {

struct HandParams {
  double stiffness = 250.0;           // K [N/m]
  double damping = 12.0;              // D [N*s/m]
  double mass = 0.2;                  // m_h riding on the tool [kg]
  double cocontraction_stiffening = 1.0;  // K, D scale by 1 + this * c
  double max_force = 15.0;            // |f_hand| saturation [N]
  double accel_filter_s = 0.01;       // low-pass of the measured acceleration [s]
};

struct TremorParams {
  double frequency_hz = 9.5;          // centre of the resonant tremor process [Hz]
  double damping_ratio = 0.1;         // bandwidth about 2 * ratio * frequency
  double amplitude_rms = 0.3e-3;      // rms per axis of the tremor offset at skill 0.5 [m]
};

// The drift is where the person believes the line (or the tip) is, wrong by a slowly
// varying amount: a function of the place on the path the person works at (an
// Ornstein-Uhlenbeck process along the arc length, drawn per (seed, task) at start()), so
// the same subject misjudges the same place alike in both conditions, however fast each
// trial went (at the tracing speed, length_scale 18 mm is a correlation time of 1.5 s).
struct DriftParams {
  double sigma = 1.2e-3;              // stationary std per in-plane axis at skill 0.5 [m]
  double length_scale = 0.018;        // correlation length along the path [m]
  double max_offset = 5e-3;           // |drift| is clamped to this [m]
};

struct MotionParams {
  double trace_speed = 0.012;         // tracing speed along the curve at skill 0.5 [m/s]
  double move_speed = 0.025;          // mean speed of point-to-point moves in the air [m/s]
  double max_lead = 0.004;            // the intended point runs at most this far ahead of the tip [m]
  double corner_radius_ref = 0.02;    // slower where the radius of curvature is below this (2/3 power law) [m]
  double hover_height = 0.003;        // lift between targets (Task 2) and before touching down [m]
  double transit_height = 0.008;      // lift in a Task 3 transit (beyond the normal corridor) [m]
  double press_force = 1.5;           // normal force while tracing [N]
  double mark_force = 2.0;            // normal force aimed at while marking [N]
  double mark_force_threshold = 1.0;  // a mark counts while the contact force is above this [N]
  double mark_dwell_s = 0.3;          // for this long [s]
  double aim_error_sd = 0.6e-3;       // per target, per in-plane axis, at skill 0.5 [m]
  double push_force = 1.5;            // learned feed-forward along the motion against the tool's friction [N]
  double extra_push_max = 4.0;        // tracing: up to this much more while the tool lags [N]
  double extra_push_rate = 3.0;       // ... built up at this rate while lagging by more than max_lead / 2 [N/s]
  double visual_time_constant_s = 0.4;  // positioning on a target: visual correction of the tip error [s]
  double visual_dead_band = 1.0e-3;   // errors below this are not seen (about the line width) [m]
  double visual_max_correction = 0.008;  // |correction| limit [m]
  double placement_tolerance = 1.0e-3;  // press a target once the tip is this close to the aim point [m]
  double phase_timeout_s = 5.0;       // a touch-down or mark that does not happen in this time is given up [s]
  bool reverse = false;               // Task 1: trace from the curve's end to its start
  // Felt guidance (the fixture's force on the tool across the line, in the plane of the
  // paper): the person stops pushing against it and learns from it where the line is.
  double guidance_filter_s = 0.3;     // low-pass of the felt force [s]
  double guidance_felt = 0.3;         // above this the visual correction stops pushing against it [N]
  double guidance_recentre_s = 0.3;   // ... and the misjudgement across the line fades at this rate [s]
  double guidance_memory_s = 3.0;     // what was learnt from the push fades over this once it stops [s]
};

struct MuscleParams {
  double rest = 0.05;                 // drive at rest [MVC]
  double trace = 0.08;                // drive while holding the tool on the paper [MVC]
  double clutch = 0.7;                // co-contraction to open the clutch [MVC]
  double channel_spread = 0.1;        // per-channel gain 1 +- this (uniform, per subject)
  double noise = 0.01;                // std of a slow per-channel fluctuation [MVC]
  double rise_time_s = 0.08;          // first-order time constant of contraction [s]
  double relax_time_s = 0.15;         // ... and of relaxation [s]
  double clutch_lead_s = 0.7;         // contraction held before lifting (the EMG chain's delay) [s]
  double relax_distance = 0.006;      // relax once the tool is this close to the transit's target (in plane) [m]
};

struct SurgeonParams {
  std::uint64_t seed = 1;
  double skill = 0.5;                 // 0 novice .. 1 expert: scales tremor, drift, aim (1.5 - skill) and speed (0.8 + 0.4 skill)
  double max_dt_s = 0.01;             // clamp of the step from the stamps [s]
  // Pedal: false: held for the whole trial; true: pressed once the tool is on the path
  // (the first trace, hover or mark), as a surgeon places the tool before enabling.
  bool pedal_on_path = false;
  HandParams hand;
  TremorParams tremor;
  DriftParams drift;
  MotionParams motion;
  MuscleParams muscle;

  // Skill scales the noise (tremor, drift, aim) by this ...
  double noise_scale() const { return 1.5 - skill; }
  // ... and the speeds (tracing, moves) by this.
  double speed_scale() const { return 0.8 + 0.4 * skill; }

  // Declares every key (type, default, unit, bounds) except seed and skill, which
  // sim-operator takes from its subject table.
  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
};

}  // namespace avf::sim
