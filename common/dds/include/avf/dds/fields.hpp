// The fields of every message type, listed once, for generic tools: JSON for
// `vfctl echo` / `vfctl pub`, and later the logger's typed columns and CSV export.
// tests/dds/test_fields.cpp checks each list against the generated TypeObject, so a field
// added to the IDL and forgotten here fails the build's tests.
#pragma once

#include "avf/dds/types.hpp"

namespace avf::dds {

#define AVF_F(name) v(#name, m.name())

template <class V> void visit_fields(msg::Counter& m, V& v) { AVF_F(name); AVF_F(value); }

template <class V> void visit_fields(msg::RobotState& m, V& v) {
  AVF_F(stamp_ns); AVF_F(seq); AVF_F(mode); AVF_F(enabled); AVF_F(q); AVF_F(dq);
  AVF_F(tau_measured); AVF_F(tau_commanded); AVF_F(tip_position); AVF_F(tip_velocity);
  AVF_F(tool_axis); AVF_F(f_h); AVF_F(trocar_error); AVF_F(trocar_rotation_error);
  AVF_F(in_contact); AVF_F(contact_force); AVF_F(applied_f_ve); AVF_F(missed_inputs);
  AVF_F(pose_resets);
}
template <class V> void visit_fields(msg::FixtureCommand& m, V& v) {
  AVF_F(stamp_ns); AVF_F(seq); AVF_F(f_ve); AVF_F(engaged); AVF_F(path_version);
}
template <class V> void visit_fields(msg::ForceBudget& m, V& v) {
  AVF_F(stamp_ns); AVF_F(source); AVF_F(f_ve_limit); AVF_F(f_ve_rate_limit); AVF_F(f_ve_reject);
  AVF_F(period_s); AVF_F(tip_mass_min); AVF_F(k_max); AVF_F(d_max);
}
template <class V> void visit_fields(msg::FixtureState& m, V& v) {
  AVF_F(stamp_ns); AVF_F(seq); AVF_F(path_id); AVF_F(path_version); AVF_F(clutch); AVF_F(s);
  AVF_F(s_dot); AVF_F(x_d); AVF_F(e_t); AVF_F(e_n); AVF_F(e_b); AVF_F(deviation);
  AVF_F(deviation_rate); AVF_F(delta_n); AVF_F(delta_b); AVF_F(gamma); AVF_F(f_ve);
  AVF_F(f_ve_tnb); AVF_F(f_h_tnb);
}
template <class V> void visit_fields(msg::FixtureParameters& m, V& v) {
  AVF_F(revision); AVF_F(request_id); AVF_F(requester); AVF_F(shape); AVF_F(virtual_mass); AVF_F(virtual_damping); AVF_F(k_t);
  AVF_F(d_t); AVF_F(k_n); AVF_F(k_b); AVF_F(d_n); AVF_F(d_b); AVF_F(delta_bar_n);
  AVF_F(delta_bar_b); AVF_F(alpha); AVF_F(f_max); AVF_F(f_rate_max);
}
template <class V> void visit_fields(msg::PathSample& m, V& v) {
  AVF_F(s); AVF_F(position); AVF_F(e_t); AVF_F(e_n);
}
template <class V> void visit_fields(msg::SplineControlPoint& m, V& v) {
  AVF_F(position); AVF_F(axis);
}
template <class V> void visit_fields(msg::Path& m, V& v) {
  AVF_F(stamp_ns); AVF_F(path_id); AVF_F(name); AVF_F(version); AVF_F(length); AVF_F(closed);
  AVF_F(degree); AVF_F(knots); AVF_F(control_points); AVF_F(u_of_s); AVF_F(sample_step);
  AVF_F(samples);
}
template <class V> void visit_fields(msg::PathEntry& m, V& v) {
  AVF_F(path_id); AVF_F(name); AVF_F(created); AVF_F(length); AVF_F(has_demonstration);
}
template <class V> void visit_fields(msg::PathLibraryIndex& m, V& v) {
  AVF_F(stamp_ns); AVF_F(active_id); AVF_F(active_version); AVF_F(recording); AVF_F(entries);
}
template <class V> void visit_fields(msg::EmgSample& m, V& v) {
  AVF_F(device_time_ns); AVF_F(sample_index); AVF_F(channel);
}
template <class V> void visit_fields(msg::EmgFrame& m, V& v) {
  AVF_F(stamp_ns); AVF_F(seq); AVF_F(source); AVF_F(sample_rate_hz); AVF_F(flags);
  AVF_F(lost_samples); AVF_F(samples);
}
template <class V> void visit_fields(msg::EmgDeviceStatus& m, V& v) {
  AVF_F(stamp_ns); AVF_F(source); AVF_F(device); AVF_F(connected); AVF_F(battery_percent);
  AVF_F(measured_rate_hz); AVF_F(samples_received); AVF_F(samples_lost); AVF_F(reconnects);
  AVF_F(detail);
}
template <class V> void visit_fields(msg::Activation& m, V& v) {
  AVF_F(stamp_ns); AVF_F(seq); AVF_F(gamma); AVF_F(mav); AVF_F(mav_normalised);
  AVF_F(clutch_open); AVF_F(calibrated); AVF_F(stale); AVF_F(bad_channels);
  AVF_F(processing_delay_s);
}
template <class V> void visit_fields(msg::Calibration& m, V& v) {
  AVF_F(stamp_ns); AVF_F(subject); AVF_F(valid); AVF_F(rest); AVF_F(mvc);
  AVF_F(prompt); AVF_F(prompt_command_id); AVF_F(prompt_stamp_ns); AVF_F(prompt_window_start_ns);
  AVF_F(prompt_lead_in_s); AVF_F(prompt_window_s);
}
template <class V> void visit_fields(msg::Pedal& m, V& v) {
  AVF_F(stamp_ns); AVF_F(seq); AVF_F(pressed); AVF_F(source);
}
template <class V> void visit_fields(msg::SessionCommand& m, V& v) {
  AVF_F(stamp_ns); AVF_F(command_id); AVF_F(kind); AVF_F(target); AVF_F(subject); AVF_F(task);
  AVF_F(condition); AVF_F(value); AVF_F(text);
}
template <class V> void visit_fields(msg::CommandReply& m, V& v) {
  AVF_F(stamp_ns); AVF_F(command_id); AVF_F(responder); AVF_F(ok); AVF_F(message);
}
template <class V> void visit_fields(msg::SessionState& m, V& v) {
  AVF_F(stamp_ns); AVF_F(session_id); AVF_F(trial_active); AVF_F(trial_id); AVF_F(subject);
  AVF_F(task); AVF_F(condition); AVF_F(trial_started_ns);
}
template <class V> void visit_fields(msg::Heartbeat& m, V& v) {
  AVF_F(stamp_ns); AVF_F(name); AVF_F(host); AVF_F(pid); AVF_F(state); AVF_F(status);
  AVF_F(uptime_ms); AVF_F(loop_rate_hz); AVF_F(loop_ticks); AVF_F(loop_overruns);
  AVF_F(loop_late_max_us); AVF_F(loop_late_mean_us); AVF_F(counters);
}
template <class V> void visit_fields(msg::Diagnostic& m, V& v) {
  AVF_F(stamp_ns); AVF_F(source); AVF_F(level); AVF_F(code); AVF_F(message);
}
template <class V> void visit_fields(msg::HandWrench& m, V& v) {
  AVF_F(stamp_ns); AVF_F(seq); AVF_F(force); AVF_F(torque);
}
template <class V> void visit_fields(msg::MuscleDrive& m, V& v) {
  AVF_F(stamp_ns); AVF_F(seq); AVF_F(drive); AVF_F(co_contraction);
}

#undef AVF_F

template <class T, class V>
concept HasFields = requires(T& t, V& v) { visit_fields(t, v); };

}  // namespace avf::dds
