#include "avf/sim/params.hpp"

#include <cmath>
#include <string>

namespace avf::sim {

void SurgeonParams::declare(config::Section& s) {
  s.number("max_dt_s", max_dt_s, {.min = 0.0, .max = 0.1, .min_exclusive = true}, "s",
           "a larger step between two robot-state stamps is clamped to this");
  s.boolean("pedal_on_path", pedal_on_path,
            "false: the pedal is held for the whole trial; true: pressed once the tool is on the path "
            "(engaged in the air, the fixture takes the nearest path point, near an open path's start "
            "possibly its end)");
  s.section("hand", "hand impedance (the force on the tool pulls it toward the intended point)",
            [this](config::Section& h) {
              h.number("stiffness", hand.stiffness, {.min = 10.0, .max = 2000.0}, "N/m",
                       "K; human hand/arm endpoint stiffness in light grasps is about 100-400 N/m");
              h.number("damping", hand.damping, {.min = 0.5, .max = 100.0}, "N*s/m",
                       "D; human endpoint damping is about 5-20 N*s/m");
              h.number("mass", hand.mass, {.min = 0.0, .max = 3.0}, "kg",
                       "hand mass riding on the tool (its inertia acts on the tip)");
              h.number("cocontraction_stiffening", hand.cocontraction_stiffening, {.min = 0.0, .max = 5.0}, "",
                       "K and D scale by 1 + this * co_contraction");
              h.number("max_force", hand.max_force, {.min = 0.0, .max = 100.0, .min_exclusive = true}, "N",
                       "saturation of the hand force");
              h.number("accel_filter_s", hand.accel_filter_s, {.min = 0.0, .max = 0.1}, "s",
                       "low-pass of the measured tip acceleration (hand mass term)");
            });
  s.section("tremor", "physiological tremor: a resonant 2nd-order process per axis", [this](config::Section& t) {
    t.number("frequency_hz", tremor.frequency_hz, {.min = 4.0, .max = 20.0}, "Hz",
             "centre frequency (physiological tremor: 8-12 Hz)");
    t.number("damping_ratio", tremor.damping_ratio, {.min = 0.01, .max = 1.0}, "",
             "of the resonance; the band is about 2 * ratio * frequency wide");
    t.number("amplitude_rms", tremor.amplitude_rms, {.min = 0.0, .max = 0.005}, "m",
             "rms per axis of the tremor offset at skill 0.5 (scaled by 1.5 - skill)");
  });
  s.section("drift", "slow drift of the intended point in the drawing plane (Ornstein-Uhlenbeck along the path)",
            [this](config::Section& d) {
              d.number("sigma", drift.sigma, {.min = 0.0, .max = 0.02}, "m",
                       "stationary std per in-plane axis at skill 0.5 (scaled by 1.5 - skill)");
              d.number("length_scale", drift.length_scale, {.min = 0.001, .max = 1.0}, "m",
                       "correlation length along the path (the same place is misjudged alike in both conditions)");
              d.number("max_offset", drift.max_offset, {.min = 0.0, .max = 0.05}, "m", "|drift| is clamped to this");
            });
  s.section("motion", "how the tasks are performed", [this](config::Section& m) {
    m.number("trace_speed", motion.trace_speed, {.min = 0.001, .max = 0.2}, "m/s",
             "tracing speed on straight parts at skill 0.5 (scaled by 0.8 + 0.4 skill)");
    m.number("move_speed", motion.move_speed, {.min = 0.001, .max = 0.5}, "m/s",
             "mean speed of point-to-point moves in the air (minimum-jerk profile)");
    m.number("max_lead", motion.max_lead, {.min = 0.0005, .max = 0.05}, "m",
             "the intended point waits when it is this far ahead of the tip along the curve");
    m.number("corner_radius_ref", motion.corner_radius_ref, {.min = 0.001, .max = 1.0}, "m",
             "tracing slows (2/3 power law, v ~ radius^(1/3)) where the radius of curvature is below this");
    m.number("hover_height", motion.hover_height, {.min = 0.0005, .max = 0.05}, "m",
             "height above the paper between targets (Task 2) and before touching down");
    m.number("transit_height", motion.transit_height, {.min = 0.001, .max = 0.1}, "m",
             "height of a Task 3 transit (beyond the fixture's normal corridor)");
    m.number("press_force", motion.press_force, {.min = 0.0, .max = 10.0}, "N", "normal force while tracing");
    m.number("mark_force", motion.mark_force, {.min = 0.0, .max = 10.0}, "N", "normal force aimed at when marking");
    m.number("mark_force_threshold", motion.mark_force_threshold, {.min = 0.0, .max = 10.0}, "N",
             "a mark counts while the contact force is above this");
    m.number("mark_dwell_s", motion.mark_dwell_s, {.min = 0.0, .max = 5.0}, "s", "... for this long");
    m.number("aim_error_sd", motion.aim_error_sd, {.min = 0.0, .max = 0.01}, "m",
             "aiming error per target and in-plane axis at skill 0.5 (scaled by 1.5 - skill)");
    m.number("push_force", motion.push_force, {.min = 0.0, .max = 10.0}, "N",
             "feed-forward push along the planned motion (the person's model of the tool's friction)");
    m.number("extra_push_max", motion.extra_push_max, {.min = 0.0, .max = 10.0}, "N",
             "tracing: the push grows by up to this much while the tool lags behind the intended point");
    m.number("extra_push_rate", motion.extra_push_rate, {.min = 0.0, .max = 100.0}, "N/s",
             "... at this rate while the lag exceeds max_lead / 2 (and decays at it otherwise)");
    m.number("visual_time_constant_s", motion.visual_time_constant_s, {.min = 0.01, .max = 10.0}, "s",
             "positioning on a target: time constant of correcting the tip error seen");
    m.number("visual_dead_band", motion.visual_dead_band, {.min = 0.0, .max = 0.01}, "m", "errors below this are not seen");
    m.number("visual_max_correction", motion.visual_max_correction, {.min = 0.0, .max = 0.05}, "m",
             "limit of the visual correction");
    m.number("placement_tolerance", motion.placement_tolerance, {.min = 0.0001, .max = 0.01}, "m",
             "a target is pressed once the tip is this close to the point aimed at (in the plane)");
    m.number("phase_timeout_s", motion.phase_timeout_s, {.min = 0.1, .max = 120.0}, "s",
             "a touch-down or mark not achieved in this time is given up");
    m.boolean("reverse", motion.reverse, "Task 1: trace from the end of the curve to its start");
    m.number("guidance_filter_s", motion.guidance_filter_s, {.min = 0.0, .max = 5.0}, "s",
             "low-pass of the felt fixture force");
    m.number("guidance_felt", motion.guidance_felt, {.min = 0.0, .max = 10.0}, "N",
             "felt across the line above this, the visual correction stops pushing against it and the misjudgement fades");
    m.number("guidance_recentre_s", motion.guidance_recentre_s, {.min = 0.01, .max = 60.0}, "s",
             "while the corridor pushes, the misjudgement across the line fades with this time constant");
    m.number("guidance_memory_s", motion.guidance_memory_s, {.min = 0.01, .max = 600.0}, "s",
             "what was learnt from the corridor fades with this time constant once it no longer pushes");
  });
  s.section("muscle", "forearm muscle drive (8 channels, fraction of MVC) for the synthetic EMG",
            [this](config::Section& u) {
              u.number("rest", muscle.rest, {.min = 0.0, .max = 1.0}, "MVC", "drive at rest");
              u.number("trace", muscle.trace, {.min = 0.0, .max = 1.0}, "MVC", "drive while holding the tool on the paper");
              u.number("clutch", muscle.clutch, {.min = 0.0, .max = 1.0}, "MVC",
                       "co-contraction that opens the virtual clutch (Task 3 transits)");
              u.number("channel_spread", muscle.channel_spread, {.min = 0.0, .max = 0.5}, "",
                       "per-channel gain 1 +- this (uniform, per subject)");
              u.number("noise", muscle.noise, {.min = 0.0, .max = 0.2}, "MVC", "std of a slow per-channel fluctuation");
              u.number("rise_time_s", muscle.rise_time_s, {.min = 0.0, .max = 2.0}, "s", "time constant of contraction");
              u.number("relax_time_s", muscle.relax_time_s, {.min = 0.0, .max = 2.0}, "s", "time constant of relaxation");
              u.number("clutch_lead_s", muscle.clutch_lead_s, {.min = 0.0, .max = 5.0}, "s",
                       "contraction held before lifting (covers the EMG chain's smoothing delay)");
              u.number("relax_distance", muscle.relax_distance, {.min = 0.0, .max = 0.1}, "m",
                       "relax once the tool is this close to the transit's target, in the plane");
            });
  for (const auto& i : validate()) s.require(false, i.key, i.reason);
}

std::vector<config::Issue> SurgeonParams::validate() const {
  std::vector<config::Issue> issues;
  auto need = [&issues](bool ok, const char* key, const std::string& why) {
    if (!ok) issues.push_back({key, why});
  };
  need(skill >= 0 && skill <= 1, "skill", "must lie in [0, 1], got " + std::to_string(skill));
  need(motion.mark_force_threshold < motion.mark_force, "motion.mark_force_threshold",
       "must be below motion.mark_force (" + std::to_string(motion.mark_force) + " N), got " +
           std::to_string(motion.mark_force_threshold));
  need(muscle.rest <= muscle.trace && muscle.trace < muscle.clutch, "muscle.clutch",
       "need rest <= trace < clutch, got " + std::to_string(muscle.rest) + ", " + std::to_string(muscle.trace) +
           ", " + std::to_string(muscle.clutch));
  need(motion.transit_height >= motion.hover_height, "motion.transit_height",
       "must be >= motion.hover_height (" + std::to_string(motion.hover_height) + " m)");
  need(hand.stiffness > 0 && hand.damping > 0, "hand.stiffness", "stiffness and damping must be > 0");
  need(std::isfinite(max_dt_s) && max_dt_s > 0, "max_dt_s", "must be > 0");
  return issues;
}

}  // namespace avf::sim
