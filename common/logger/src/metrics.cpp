#include "avf/logger/metrics.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace avf::logger {

void MetricsOptions::validate() const {
  if (!(mark_capture_radius > 0) || !std::isfinite(mark_capture_radius)) throw std::invalid_argument("mark_capture_radius must be > 0");
  if (!(mark_window_s > 0) || !std::isfinite(mark_window_s)) throw std::invalid_argument("mark_window_s must be > 0");
  if (!(contact_debounce_s >= 0) || !std::isfinite(contact_debounce_s)) throw std::invalid_argument("contact_debounce_s must be >= 0");
  if (!(mark_press_force >= 0) || !std::isfinite(mark_press_force)) throw std::invalid_argument("mark_press_force must be >= 0");
}

double quantile_sorted(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

Stats describe(std::vector<double> values) { return describe_in_place(values); }

Stats describe_in_place(std::vector<double>& values) {
  Stats s;
  s.count = values.size();
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  s.median = quantile_sorted(values, 0.5);
  s.q1 = quantile_sorted(values, 0.25);
  s.q3 = quantile_sorted(values, 0.75);
  s.iqr = s.q3 - s.q1;
  s.max = values.back();
  s.min = values.front();
  return s;
}

namespace {

struct Episode {
  std::size_t first, last;  // sample indices, inclusive
};

std::vector<Episode> contact_episodes(const std::vector<TrialSample>& samples, double debounce_s) {
  std::vector<Episode> out;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (!samples[k].in_contact) continue;
    // Adjacent contact samples, or a break shorter than the debounce: the same episode.
    if (!out.empty() && (out.back().last + 1 == k ||
                         samples[k].t - samples[out.back().last].t <= debounce_s + 1e-12)) {
      out.back().last = k;
    } else {
      out.push_back({k, k});
    }
  }
  return out;
}

}  // namespace

TrialMetrics compute_trial_metrics(const std::vector<TrialSample>& samples,
                                   const MetricsReference& ref, const MetricsOptions& options) {
  MetricsScratch scratch;
  return compute_trial_metrics(samples, ref, options, scratch);
}

TrialMetrics compute_trial_metrics(const std::vector<TrialSample>& samples, const MetricsReference& ref,
                                   const MetricsOptions& options, MetricsScratch& scratch) {
  if (ref.path.empty()) throw std::invalid_argument("metrics: the reference path is empty");
  options.validate();
  TrialMetrics m;
  m.samples = samples.size();
  Eigen::Vector3d n = ref.plane_normal;
  if (!(n.norm() > 1e-9) || !n.allFinite()) throw std::invalid_argument("metrics: the plane normal is zero or not finite");
  n.normalize();
  const Eigen::Matrix3d plane = Eigen::Matrix3d::Identity() - n * n.transpose();

  path::Frame f;
  std::vector<double>& tracking = scratch.tracking;
  tracking.clear();
  tracking.reserve(samples.size());  // at most one per sample: no doubling
  double sum_fn = 0, sum_fb = 0;
  std::size_t force_samples = 0;
  for (const auto& s : samples) {
    if (!s.p_tip.allFinite()) continue;
    // Forces on the frame at the closest point of the tip itself.
    ref.path.evaluate(ref.path.project_global(s.p_tip), f);
    const Eigen::Vector3d e_b = f.e_t.cross(f.e_n);
    if (s.f_h.allFinite()) {
      sum_fn += std::abs(s.f_h.dot(f.e_n));
      sum_fb += std::abs(s.f_h.dot(e_b));
      ++force_samples;
    }
    if (s.in_contact) {
      ++m.contact_samples;
      // Tracking error in the drawing plane: the tip's projection onto the plane and the
      // closest path point to it, their difference projected onto the plane.
      const Eigen::Vector3d p_plane = s.p_tip - n * n.dot(s.p_tip - f.position);
      ref.path.evaluate(ref.path.project_global(p_plane), f);
      tracking.push_back((plane * (s.p_tip - f.position)).norm());
    }
  }
  m.tracking_error = describe_in_place(tracking);
  if (force_samples > 0) {
    m.force_n_mean_abs = sum_fn / static_cast<double>(force_samples);
    m.force_b_mean_abs = sum_fb / static_cast<double>(force_samples);
  }

  if (!ref.targets.empty()) {
    std::vector<Eigen::Vector3d> e_b_at(ref.targets.size());
    for (std::size_t i = 0; i < ref.targets.size(); ++i) {
      ref.path.evaluate(ref.path.project_global(ref.targets[i]), f);
      e_b_at[i] = f.e_t.cross(f.e_n).normalized();
    }
    std::set<int> marked;
    std::vector<double> err_b, err_b_abs;
    for (const auto& ep : contact_episodes(samples, options.contact_debounce_s)) {
      // The press: the first contact sample at the marking force (a brush is no mark).
      std::size_t press = ep.first;
      while (press <= ep.last && !(samples[press].in_contact && samples[press].contact_force >= options.mark_press_force))
        ++press;
      if (press > ep.last) {
        ++m.touches;
        continue;
      }
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      std::size_t count = 0;
      const double t0 = samples[press].t;
      for (std::size_t k = press; k <= ep.last && samples[k].t - t0 <= options.mark_window_s + 1e-12; ++k) {
        if (!samples[k].in_contact || !samples[k].p_tip.allFinite()) continue;
        sum += samples[k].p_tip;
        ++count;
      }
      if (count == 0) continue;
      const Eigen::Vector3d onset = sum / static_cast<double>(count);
      int best = -1;
      double best_d = options.mark_capture_radius;
      for (std::size_t i = 0; i < ref.targets.size(); ++i) {
        const double d = (plane * (onset - ref.targets[i])).norm();
        if (d <= best_d) {
          best_d = d;
          best = static_cast<int>(i);
        }
      }
      if (best < 0) continue;
      Mark mk;
      mk.target = best;
      mk.t_onset = t0;
      mk.position = onset;
      mk.distance = best_d;
      mk.error_b = (onset - ref.targets[static_cast<std::size_t>(best)]).dot(e_b_at[static_cast<std::size_t>(best)]);
      m.marks.push_back(mk);
      marked.insert(best);
      err_b.push_back(mk.error_b);
      err_b_abs.push_back(std::abs(mk.error_b));
    }
    m.targets_marked = marked.size();
    m.target_error_b = describe(err_b);
    m.target_error_b_abs = describe(err_b_abs);
  }
  return m;
}

std::vector<MetricRow> TrialMetrics::rows() const {
  std::vector<MetricRow> r;
  auto add = [&r](std::string name, double v, std::string unit) {
    if (std::isfinite(v)) r.push_back({std::move(name), v, std::move(unit)});
  };
  add("samples", static_cast<double>(samples), "count");
  add("contact_samples", static_cast<double>(contact_samples), "count");
  add("tracking_error_count", static_cast<double>(tracking_error.count), "count");
  if (tracking_error.count > 0) {
    add("tracking_error_mean", tracking_error.mean, "m");
    add("tracking_error_median", tracking_error.median, "m");
    add("tracking_error_iqr", tracking_error.iqr, "m");
    add("tracking_error_max", tracking_error.max, "m");
  }
  add("force_n_mean_abs", force_n_mean_abs, "N");
  add("force_b_mean_abs", force_b_mean_abs, "N");
  add("marks", static_cast<double>(marks.size()), "count");
  if (!marks.empty() || touches > 0) add("touches", static_cast<double>(touches), "count");
  if (!marks.empty()) {
    add("targets_marked", static_cast<double>(targets_marked), "count");
    add("target_error_b_mean_abs", target_error_b_abs.mean, "m");
    add("target_error_b_median_abs", target_error_b_abs.median, "m");
    add("target_error_b_iqr", target_error_b.iqr, "m");
    add("target_error_b_max_abs", target_error_b_abs.max, "m");
    add("target_error_b_mean", target_error_b.mean, "m");
    for (std::size_t i = 0; i < marks.size(); ++i) {
      add("mark_" + std::to_string(i) + "_target", marks[i].target, "index");
      add("mark_" + std::to_string(i) + "_error_b", marks[i].error_b, "m");
    }
  }
  return r;
}

Eigen::Vector3d fit_plane_normal(const path::Path& path) {
  const auto& samples = path.samples();
  Eigen::Vector3d mean_n = Eigen::Vector3d::Zero(), centroid = Eigen::Vector3d::Zero();
  for (const auto& s : samples) {
    mean_n += s.e_n;
    centroid += s.position;
  }
  if (samples.empty()) return Eigen::Vector3d::UnitZ();
  centroid /= static_cast<double>(samples.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& s : samples) cov += (s.position - centroid) * (s.position - centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const auto& ev = eig.eigenvalues();  // ascending
  Eigen::Vector3d n;
  if (ev(1) > 1e-6 * ev(2) && ev(1) > 1e-14) {
    n = eig.eigenvectors().col(0);
  } else {  // (nearly) straight: no plane from the geometry, take the mean tool axis
    const Eigen::Vector3d t = eig.eigenvectors().col(2);
    n = mean_n - t * t.dot(mean_n);
    if (n.norm() < 1e-9) n = t.unitOrthogonal();
  }
  n.normalize();
  if (n.dot(mean_n) < 0) n = -n;
  return n;
}

}  // namespace avf::logger
