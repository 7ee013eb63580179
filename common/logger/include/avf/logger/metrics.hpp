// The paper's objective metrics of one trial (Sec. IV, "Tracking Error" and
// "Interaction Forces"), computed from the recorded robot states and a reference path.
// Pure: no DDS, no database. Definitions (docs/logger.md):
//
//  tracking error  e(k) = || P (p_tip(k) - phi(s*(k))) ||, P = I - n n^T the projection
//                  onto the drawing plane (unit normal n), s*(k) the arc length of the
//                  path point closest to P p_tip(k) (the path lies in the plane), over the
//                  samples with in_contact; reported as mean, median, IQR (q3 - q1), max.
//  mark            a contact episode (a maximal run of in_contact samples; runs separated
//                  by less than contact_debounce_s are one episode) that presses: its
//                  contact force reaches mark_press_force. Its position is the mean tip
//                  position over mark_window_s from the first such sample; within
//                  mark_capture_radius (in the plane) of a target centre, it marks the
//                  nearest such target. Every mark counts (a target pressed twice gives
//                  two marks); an episode that never presses is a touch, not a mark.
//  target error    x_b = (p_mark - c) . e_b(s_c), c the target centre, s_c its closest
//                  point on the path: the binormal component the paper analyses;
//                  reported per mark (signed) and as mean |x_b|, median |x_b|, IQR of x_b
//                  (signed, as the paper's boxplots), max |x_b|.
//  forces          f_n(k) = f_h(k) . e_n(s(k)), f_b(k) = f_h(k) . e_b(s(k)), s(k) the
//                  closest path point to p_tip(k); mean |f_n| and mean |f_b| over every
//                  sample of the trial (the paper's Table of average forces).
//
// Quantiles interpolate linearly between order statistics (numpy's default, "type 7").
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

#include "avf/path/path.hpp"

namespace avf::logger {

struct TrialSample {
  double t = 0;                                       // [s] (RobotState.stamp_ns * 1e-9)
  Eigen::Vector3d p_tip = Eigen::Vector3d::Zero();    // tool tip, base frame [m]
  Eigen::Vector3d f_h = Eigen::Vector3d::Zero();      // user force at the tip, base frame [N]
  bool in_contact = false;
  double contact_force = 0;                           // normal force of the surface on the tip [N]
};

struct MetricsOptions {
  double mark_capture_radius = 0.01;  // onset within this of a target centre, in the plane [m]
  double mark_window_s = 0.1;         // onset position: mean over this first part of the contact [s]
  double contact_debounce_s = 0.02;   // contact breaks shorter than this do not end an episode [s]
  double mark_press_force = 1.0;      // an episode marks once its contact force reaches this [N]
  void validate() const;              // throws std::invalid_argument naming the option
};

struct MetricsReference {
  path::Path path;                                       // the reference path of the trial
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitZ();  // drawing-plane normal (normalised inside)
  std::vector<Eigen::Vector3d> targets;                  // target centres (empty: no target metrics)
  std::string source;                                    // where it came from ("path topic v3", "task file ...")
};

struct Stats {
  std::size_t count = 0;
  double mean = 0, median = 0, q1 = 0, q3 = 0, iqr = 0, max = 0, min = 0;
};
// Statistics of `values` (count 0 and zeros for an empty input).
Stats describe(std::vector<double> values);
// The same, sorting `values` in place (no copy).
Stats describe_in_place(std::vector<double>& values);
// Linear-interpolation quantile of sorted values, q in [0, 1]; precondition: non-empty.
double quantile_sorted(const std::vector<double>& sorted, double q);

struct Mark {
  int target = -1;            // index into MetricsReference::targets
  double t_onset = 0;         // [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double error_b = 0;         // signed binormal error [m]
  double distance = 0;        // in-plane distance from the centre [m]
};

struct MetricRow {
  std::string name;
  double value = 0;
  std::string unit;
};

struct TrialMetrics {
  std::size_t samples = 0, contact_samples = 0;
  Stats tracking_error;              // [m]
  std::vector<Mark> marks;
  std::size_t targets_marked = 0;    // distinct targets with at least one mark
  std::size_t touches = 0;           // contact episodes that never pressed (not marks)
  Stats target_error_b_abs;          // |x_b| [m]
  Stats target_error_b;              // signed x_b [m]
  double force_n_mean_abs = 0;       // [N]
  double force_b_mean_abs = 0;       // [N]
  // The rows of the metrics table (names in docs/logger.md); only finite values.
  std::vector<MetricRow> rows() const;
};

// Precondition: samples in time order. Throws std::invalid_argument for an empty path.
TrialMetrics compute_trial_metrics(const std::vector<TrialSample>& samples,
                                   const MetricsReference& reference, const MetricsOptions& options);

// The per-sample storage of compute_trial_metrics, kept by a caller that scores trial
// after trial (experiment-logger) so that it is reused: it grows only for a trial longer
// than any before (8 B per sample).
struct MetricsScratch {
  std::vector<double> tracking;  // the contact samples' tracking errors
};
// The same metrics, with the storage of `scratch` (the same arithmetic, bit for bit).
TrialMetrics compute_trial_metrics(const std::vector<TrialSample>& samples, const MetricsReference& reference,
                                   const MetricsOptions& options, MetricsScratch& scratch);

// Unit normal of the plane best fitting the path's table (least squares, the direction of
// least spread), oriented so that it agrees with the mean e_n. For a path with no clear
// plane (a straight line) this is the mean e_n orthogonalised against the tangent.
Eigen::Vector3d fit_plane_normal(const path::Path& path);

}  // namespace avf::logger
