// Path::fit: from a kinesthetic-teaching demonstration to the arc-length table (paper
// Sec. II-A: cubic B-spline through the recorded tip positions, arc-length
// parameterisation, frame from the recorded tool axis).
//
// A hand-guided demonstration rests (before, after and during the motion), trembles and
// is noisy, and its raw polyline is useless as a parameter: at 1 kHz, 0.2 mm of noise per
// sample adds ~0.4 mm of polyline length per millisecond, against ~0.03 mm of motion. So:
//
//  1. Spatial sampling (as Braglia, Tebaldi and Biagiotti do before fitting): walk the
//     samples in time order and close a bin when a sample (averaged with two neighbours on
//     each side, so one noisy sample does not) is resample_step away from the previous
//     bin's centroid.
//     A resting hand fills one bin whatever it does inside it: rest, duplicate points and
//     tremor smaller than the step leave single points, not a zigzag. The centroids are
//     resampled at a constant arc-length step.
//  2. First fit: least-squares cubic B-spline (positions and axes on one knot vector,
//     knots every smoothing_length, the smoothing penalty of path_bspline.cpp) over the
//     chord-length parameter of those points. Robust, but the centroid of a curved bin
//     lies inside the curve (by b^2 / 24r for a bin of length b: 0.4 um at r = 50 mm).
//  3. Second fit, of the samples themselves at corrected parameters: every sample is
//     projected onto the first curve (warm-started, in time order, so a branch crossing
//     nearby is not taken) and gets the arc length of its foot point. Its weight is the
//     arc length it stands for (half the gap to its neighbours in s, at most one step), so
//     the data term approximates the integral of the squared error along the curve and
//     nothing is averaged across a bend (the analytic tests recover circles to 1e-11).
//     Rests (the tool within one step for longer than rest_time, about one tremor
//     period) enter as their centroid instead, with the weight of a knot span: the tremor
//     is averaged in time, and the open ends of a path sit at the rests there. An open
//     path whose demonstration starts or stops moving extends along the end tangent to
//     the first or last sample.
//  4. Arc-length table of the second curve (path.cpp), with the axis check.
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>

#include "avf/path/path.hpp"
#include "path_bspline.hpp"

namespace avf::path {

namespace {

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

struct Point {
  Eigen::Vector3d position, axis;
};

Eigen::Vector3d unit_or(const Eigen::Vector3d& v, const Eigen::Vector3d& fallback) {
  const double n = v.norm();
  return n > 1e-12 ? Eigen::Vector3d(v / n) : fallback;
}

void check_demo(const std::vector<DemoSample>& demo, const FitOptions& o) {
  if (demo.size() > o.max_samples) {
    throw PathError("too many samples: the demonstration has " + std::to_string(demo.size()) +
                    " samples, at most " + std::to_string(o.max_samples) +
                    " (max_samples) are fitted: record a shorter one or keep every k-th sample");
  }
  if (demo.size() < o.min_samples) {
    throw PathError("too few samples: the demonstration has " + std::to_string(demo.size()) +
                    " samples, at least " + std::to_string(o.min_samples) +
                    " (min_samples) are needed");
  }
  for (std::size_t i = 0; i < demo.size(); ++i) {
    const DemoSample& d = demo[i];
    const std::string at = "sample " + std::to_string(i) + " of the demonstration: ";
    if (!std::isfinite(d.t)) throw PathError(at + "the time stamp is not finite");
    if (!d.position.allFinite()) throw PathError(at + "the tip position is not finite (NaN or infinite)");
    if (!d.axis.allFinite()) throw PathError(at + "the tool axis is not finite (NaN or infinite)");
    if (!(d.axis.norm() > 1e-9)) throw PathError(at + "the tool axis has zero length");
    if (i > 0 && d.t < demo[i - 1].t) {
      throw PathError(at + fmt("time goes backwards (t = %.6f s after %.6f s): samples must be in "
                               "time order", d.t, demo[i - 1].t));
    }
  }
}

// Positions averaged over their neighbours (at most kSpikeNeighbours on each side, within
// kSpikeWindow / 2 in time), used only to decide which bin a sample falls in: a single
// noisy sample must not close a bin and split a rest into short pieces. Tremor (~10 Hz)
// passes, so a rest is recognised while its amplitude stays below about half of
// resample_step. Bounded in samples too, so that a fast or sparse demonstration is not
// averaged across a bend.
constexpr double kSpikeWindow = 0.01;  // [s]
constexpr std::size_t kSpikeNeighbours = 2;

std::vector<Eigen::Vector3d> despiked(const std::vector<DemoSample>& demo) {
  const std::size_t n = demo.size();
  std::vector<Eigen::Vector3d> prefix(n + 1, Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + demo[i].position;
  std::vector<Eigen::Vector3d> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t lo = i, hi = i + 1;  // window [lo, hi)
    while (lo > 0 && i - lo < kSpikeNeighbours && demo[lo - 1].t >= demo[i].t - 0.5 * kSpikeWindow) --lo;
    while (hi < n && hi - i <= kSpikeNeighbours && demo[hi].t <= demo[i].t + 0.5 * kSpikeWindow) ++hi;
    out[i] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  return out;
}

// Step 1a: centroids of spatial bins (see the file comment), with the samples they hold.
struct Bin {
  Point centroid;
  std::size_t first = 0, count = 0;  // samples demo[first .. first + count)
};

std::vector<Bin> spatial_bins(const std::vector<DemoSample>& demo, double step) {
  const std::vector<Eigen::Vector3d> smooth = despiked(demo);
  std::vector<Bin> out;
  Eigen::Vector3d reference = smooth.front();
  Eigen::Vector3d sum_p = Eigen::Vector3d::Zero(), sum_a = Eigen::Vector3d::Zero();
  std::size_t first = 0, count = 0;
  auto close_bin = [&] {
    const Eigen::Vector3d centroid = sum_p / static_cast<double>(count);
    const Eigen::Vector3d fallback = out.empty() ? demo.front().axis.normalized() : out.back().centroid.axis;
    out.push_back({{centroid, unit_or(sum_a, fallback)}, first, count});
    reference = centroid;
    sum_p.setZero();
    sum_a.setZero();
    first += count;
    count = 0;
  };
  for (std::size_t i = 0; i < demo.size(); ++i) {
    if (count > 0 && (smooth[i] - reference).norm() >= step) close_bin();
    sum_p += smooth[i];
    sum_a += demo[i].axis.normalized();
    ++count;
  }
  close_bin();
  return out;
}

// Rests: runs of consecutive bins whose centroids stay within `step` of the run's first
// one for longer than rest_time (the arrival, the rest however fragmented by tremor, and
// nothing of the departure, which is more than a step from the arrival). A slow passage
// (below about 1.3 step / rest_time) also counts, which costs nothing: it becomes one
// point per 1.3 steps, finer than the knots. Returns, per bin, its rest group or -1.
std::vector<long> rest_groups(const std::vector<Bin>& bins, const std::vector<DemoSample>& demo,
                              double rest_time, double step) {
  const std::size_t m = bins.size();
  std::vector<long> group(m, -1);
  long id = 0;
  for (std::size_t k = 0; k < m;) {
    std::size_t j = k + 1;
    while (j < m && (bins[j].centroid.position - bins[k].centroid.position).norm() < step) ++j;
    const double duration = demo[bins[j - 1].first + bins[j - 1].count - 1].t - demo[bins[k].first].t;
    if (duration > rest_time) {
      for (std::size_t i = k; i < j; ++i) group[i] = id;
      ++id;
      k = j;
    } else {
      ++k;
    }
  }
  return group;
}

// Step 1b: points at a constant arc-length step along a polyline (ends kept).
std::vector<Point> resample(const std::vector<Point>& poly, double step, double& length) {
  std::vector<Point> out{poly.front()};
  double travelled = 0;  // along the polyline
  double next = step;    // arc length of the next point
  for (std::size_t i = 1; i < poly.size(); ++i) {
    const Eigen::Vector3d seg = poly[i].position - poly[i - 1].position;
    const double len = seg.norm();
    if (len == 0.0) continue;  // duplicate point
    while (travelled + len >= next) {
      const double f = (next - travelled) / len;
      const Eigen::Vector3d axis = (1 - f) * poly[i - 1].axis + f * poly[i].axis;
      out.push_back({poly[i - 1].position + f * seg, unit_or(axis, poly[i - 1].axis)});
      next += step;
    }
    travelled += len;
  }
  const double tail = travelled - (next - step);  // from the last point to the end
  if (tail > 0.25 * step || out.size() == 1) out.push_back(poly.back());
  else out.back() = poly.back();
  length = travelled;
  return out;
}

// Weight of each parameter: the arc length it stands for, half the gap to each neighbour
// in sorted order (wrapping over `period` if closed), at most `cap`.
std::vector<double> gap_weights(const std::vector<double>& u, bool closed, double period, double cap) {
  const std::size_t m = u.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return u[a] < u[b]; });
  std::vector<double> w(m, 0.0);
  for (std::size_t r = 0; r < m; ++r) {
    double before, after;
    if (r > 0) before = u[order[r]] - u[order[r - 1]];
    else before = closed ? u[order[0]] + period - u[order[m - 1]] : 0.0;
    if (r + 1 < m) after = u[order[r + 1]] - u[order[r]];
    else after = closed ? u[order[0]] + period - u[order[m - 1]] : 0.0;
    w[order[r]] = 0.5 * (std::min(before, cap) + std::min(after, cap));
  }
  return w;
}

[[noreturn]] void too_short(double travelled, double min_length) {
  throw PathError(fmt("the demonstration is too short: the tool tip travelled %.1f mm along its "
                      "path, at least %.1f mm (min_length) are needed", travelled * 1e3, min_length * 1e3));
}

}  // namespace

void FitOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(resample_step)) throw PathError(fmt("FitOptions: resample_step must be positive and finite (got %g m)", resample_step));
  if (!std::isfinite(smoothing_length) || smoothing_length < 2 * resample_step) {
    throw PathError(fmt("FitOptions: smoothing_length (%g m) must be at least twice resample_step "
                        "(%g m), so that every control span holds two resampled points",
                        smoothing_length, resample_step));
  }
  if (!positive(table_step)) throw PathError(fmt("FitOptions: table_step must be positive and finite (got %g m)", table_step));
  if (!std::isfinite(min_length) || min_length < 0) throw PathError(fmt("FitOptions: min_length must be >= 0 (got %g m)", min_length));
  if (min_samples < 4) throw PathError("FitOptions: min_samples must be at least 4 (a cubic needs 4 points), got " + std::to_string(min_samples));
  if (!(max_axis_tangent_cos > 0 && max_axis_tangent_cos < 1)) {
    throw PathError(fmt("FitOptions: max_axis_tangent_cos must lie in (0, 1) (got %g)", max_axis_tangent_cos));
  }
  if (!positive(rest_time)) throw PathError(fmt("FitOptions: rest_time must be positive and finite (got %g s)", rest_time));
  if (!positive(max_closure_gap)) throw PathError(fmt("FitOptions: max_closure_gap must be positive and finite (got %g m)", max_closure_gap));
  if (!std::isfinite(smoothing_penalty) || smoothing_penalty < 0) {
    throw PathError(fmt("FitOptions: smoothing_penalty must be >= 0 (got %g)", smoothing_penalty));
  }
  if (max_samples < min_samples) {
    throw PathError("FitOptions: max_samples (" + std::to_string(max_samples) + ") must be at least min_samples (" +
                    std::to_string(min_samples) + ")");
  }
  if (!positive(max_length)) throw PathError(fmt("FitOptions: max_length must be positive and finite (got %g m)", max_length));
  if (max_table_samples < 16) {
    throw PathError("FitOptions: max_table_samples must be at least 16, got " + std::to_string(max_table_samples));
  }
}

Path Path::fit(const std::vector<DemoSample>& demo, const FitOptions& o) {
  o.validate();
  check_demo(demo, o);
  const double h = o.resample_step;

  // 1. Spatial sampling.
  const std::vector<Bin> bins = spatial_bins(demo, h);
  if (bins.size() < 2) {
    double spread = 0;
    for (const DemoSample& d : demo) spread = std::max(spread, (d.position - demo.front().position).norm());
    throw PathError(fmt("the tool did not move: all %.0f samples lie within %.3f mm of the first one "
                        "(less than resample_step, %.3f mm)", static_cast<double>(demo.size()),
                        spread * 1e3, h * 1e3));
  }
  std::vector<Point> centroids;
  for (const Bin& b : bins) centroids.push_back(b.centroid);
  // The bounds on what grows with the length, before anything of that size exists: the
  // resampled points (length / h), the knots (length / smoothing_length), the first
  // curve's table (length / (h / 4)) and the path's (length / table_step).
  double binned = 0;
  for (std::size_t k = 1; k < centroids.size(); ++k) binned += (centroids[k].position - centroids[k - 1].position).norm();
  if (binned > o.max_length) {
    throw PathError(fmt("the tool tip travelled %.1f m along the demonstration, more than the %.1f m a path may "
                        "be (max_length): are the positions in metres, and is it one motion?",
                        binned, o.max_length));
  }
  const double finest_step = std::min(0.25 * h, o.table_step);
  const double table_samples = (binned + 4 * h) / finest_step + 2;
  if (table_samples > static_cast<double>(o.max_table_samples)) {
    throw PathError(fmt("the path would need %.0f table samples (%.3f m at a step of %g m, the finer of "
                        "table_step and resample_step / 4)", table_samples, binned, finest_step) +
                    ", more than " + std::to_string(o.max_table_samples) +
                    " (max_table_samples): use a coarser table_step or resample_step");
  }
  double travelled = 0;
  std::vector<Point> q = resample(centroids, h, travelled);
  // The centroids of the end bins lie inside the ends (by half a bin when moving).
  travelled += (centroids.front().position - demo.front().position).norm() +
               (centroids.back().position - demo.back().position).norm();
  if (travelled < o.min_length) too_short(travelled, o.min_length);

  if (o.closed) {
    // Cut the demonstration where it comes back closest to its start: walking back from
    // its end to the first minimum of the distance to the start (an overshoot is cut, a
    // path that crosses its start half-way, like a figure eight, is not).
    std::size_t close = q.size() - 1;
    double gap = (q.back().position - q.front().position).norm();
    while (close > q.size() / 2) {
      const double g = (q[close - 1].position - q.front().position).norm();
      if (!(g < gap)) break;
      gap = g;
      --close;
    }
    if (gap > o.max_closure_gap) {
      throw PathError(fmt("closed path requested, but the demonstration ends %.1f mm from where it "
                          "started (at most %.1f mm, max_closure_gap): finish at the start point",
                          gap * 1e3, o.max_closure_gap * 1e3));
    }
    q.resize(close + 1);
    if (gap < 0.5 * h && q.size() > 4) q.pop_back();  // it is the start point again
    if (q.size() < 4) throw PathError("closed path requested, but the demonstration has fewer than 4 distinct points");
  }

  // 2. First fit over the chord-length parameter.
  detail::FitData first;
  first.u.resize(q.size());
  first.u[0] = 0;
  for (std::size_t j = 1; j < q.size(); ++j) {
    first.u[j] = first.u[j - 1] + (q[j].position - q[j - 1].position).norm();
  }
  const double period = o.closed ? first.u.back() + (q.front().position - q.back().position).norm() : first.u.back();
  for (const Point& p : q) {
    first.position.push_back(p.position);
    first.axis.push_back(p.axis);
  }
  first.weight = gap_weights(first.u, o.closed, period, h);
  const Path rough = sample_spline(
      detail::fit_spline(first, 0.0, period, o.closed, o.smoothing_length, o.smoothing_penalty),
      o.closed, 0.25 * h, 2.0 /* no axis check on the first pass */);

  // 3. Parameter correction: every sample at the arc length of its foot point.
  const double L1 = rough.length();
  Frame start, end;
  rough.evaluate(0.0, start);
  rough.evaluate(L1, end);
  detail::FitData second;
  second.u.reserve(demo.size());
  second.position.reserve(demo.size());
  second.axis.reserve(demo.size());
  // The points of the second fit: every sample, except that each rest is its centroid.
  const std::vector<long> group = rest_groups(bins, demo, o.rest_time, h);
  // The demonstration starts where the first curve does: tracking starts at s = 0 (a
  // global projection could pick another branch through the start, as in a figure eight).
  double s = 0.0;
  Eigen::Vector3d previous = demo.front().position;
  // An open path that starts (ends) with a rest starts (ends) at the rest's centroid:
  // samples past it are tremor, not path. Otherwise the demonstration began (stopped)
  // moving and the path extends along the end tangent to the first (last) sample.
  std::vector<std::size_t> rests;  // indices of rest centroids in `second`
  const bool rest_at_start = group.front() >= 0;
  const bool rest_at_end = group.back() >= 0;
  auto add = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& axis, bool rest) {
    // Far enough for the step between points, too short to reach another branch.
    s = rough.project_local(x, s, 2.0 * h + 2.0 * (x - previous).norm());
    previous = x;
    double t = s;
    if (!o.closed && !rest) {
      if (s <= 0.0) {
        if (rest_at_start) return;
        t = std::min(0.0, (x - start.position).dot(start.e_t));
      }
      if (s >= L1) {
        if (rest_at_end) return;
        t = std::max(L1, L1 + (x - end.position).dot(end.e_t));
      }
      if (t < -h || t > L1 + h) return;  // beyond an end by more than a step
    }
    second.u.push_back(t);
    second.position.push_back(x);
    second.axis.push_back(axis);
    if (rest) rests.push_back(second.u.size() - 1);
  };
  for (std::size_t k = 0; k < bins.size();) {
    if (group[k] < 0) {
      for (std::size_t j = bins[k].first; j < bins[k].first + bins[k].count; ++j) {
        add(demo[j].position, demo[j].axis.normalized(), false);
      }
      ++k;
      continue;
    }
    Eigen::Vector3d sum_p = Eigen::Vector3d::Zero(), sum_a = Eigen::Vector3d::Zero();
    double count = 0;
    for (const long id = group[k]; k < bins.size() && group[k] == id; ++k) {
      sum_p += bins[k].centroid.position * static_cast<double>(bins[k].count);
      sum_a += bins[k].centroid.axis * static_cast<double>(bins[k].count);
      count += static_cast<double>(bins[k].count);
    }
    add(sum_p / count, unit_or(sum_a, bins[k - 1].centroid.axis), true);
  }
  double u_begin = 0, u_end = L1;
  if (!o.closed) {
    const auto [lo, hi] = std::minmax_element(second.u.begin(), second.u.end());
    u_begin = *lo;
    u_end = *hi;
    for (double& u : second.u) u -= u_begin;  // the knot vector starts at 0
    u_end -= u_begin;
    u_begin = 0;
  }
  second.weight = gap_weights(second.u, o.closed, u_end - u_begin, h);
  // A rest is the best measured point of a demonstration (hundreds of samples, tremor
  // averaged over its periods), and where the surgeon meant to be: it weighs as much as
  // a knot span of motion, which pins the ends of an open path to the rests there.
  for (std::size_t i : rests) second.weight[i] = std::max(second.weight[i], o.smoothing_length);
  Path path = sample_spline(
      detail::fit_spline(second, u_begin, u_end, o.closed, o.smoothing_length, o.smoothing_penalty),
      o.closed, o.table_step, o.max_axis_tangent_cos);
  if (path.length() < o.min_length) too_short(path.length(), o.min_length);
  return path;
}

}  // namespace avf::path
