// The reference path phi(s) of the virtual fixture (paper Sec. II-A): fitted from a
// kinesthetic-teaching demonstration, parameterised by arc length, with the moving
// frame {e_t, e_n, e_b} built from the recorded tool axis.
//
// Units: metres, seconds. Frames in the robot base frame.
// Evaluation and projection are allocation-free and O(1) / O(window) per call: the
// 1 kHz path uses them. Fitting and serialisation allocate and may throw PathError.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace avf::path {

// A rejected demonstration or a malformed path file; what() is a sentence a person reads.
class PathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One recorded sample of a demonstration.
struct DemoSample {
  double t = 0;                                 // [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // tool tip, base frame [m]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     // tool approach axis (need not be unit)
};

struct FitOptions {
  double resample_step = 1e-3;      // spatial resampling step before fitting [m]
  double smoothing_length = 4e-3;   // control-point spacing of the smoothing fit [m]
  double table_step = 2e-4;         // arc-length step of the lookup table [m]
  double min_length = 0.01;         // shorter demonstrations are rejected [m]
  std::size_t min_samples = 20;     // fewer samples are rejected
  double max_axis_tangent_cos = 0.97;  // |axis . tangent| above this anywhere: rejected
  bool closed = false;              // closed curve (s wraps) instead of open (s clamps)
  // Where the tool stays within resample_step for longer than this (a rest, or a slow
  // passage), its samples count as one point, their centroid, so that tremor is averaged
  // in time instead of being fitted as a hook or an S. About one tremor period [s].
  double rest_time = 0.1;
  // Closed curves only: the demonstration must come back to within this of its start [m].
  double max_closure_gap = 5e-3;
  // Weight of the smoothing penalty relative to the data (the jumps of the third
  // derivative at the knots, i.e. changes of curvature: lines, circles and helices are
  // not pulled); 0: plain least squares. The smoothing comes mostly from
  // smoothing_length; this damps the wiggles noise leaves between knots.
  double smoothing_penalty = 0.005;
  // Bounds (issue 15: a 50 MB file once ran for minutes into gigabytes). The work and
  // memory of a fit grow with the samples and with the distance the tip travelled: the
  // resampled points, the knots and the table samples are that distance over a step, so
  // a demonstration in millimetres instead of metres, or noise of centimetres, asks for
  // millions of each. Each bound is checked before anything of that size is allocated,
  // and the refusal names it. About 250 bytes per sample and 100 per table sample.
  std::size_t max_samples = 1'000'000;      // 16 min at 1 kHz
  double max_length = 10.0;                 // distance travelled by the tip (binned) [m]
  std::size_t max_table_samples = 2'000'000;  // of the finer of the two tables (see path_fit.cpp)
  void validate() const;            // throws PathError naming the bad option
};

// Position and frame at an arc length.
struct Frame {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_t = Eigen::Vector3d::UnitX();
  Eigen::Vector3d e_n = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d e_b = -Eigen::Vector3d::UnitY();
};

class Path {
 public:
  Path() = default;

  // Fits a path to a demonstration; throws PathError with the reason if it is degenerate
  // (too few samples, too short, not moving, non-finite values, axis parallel to motion)
  // or beyond a bound of FitOptions (max_samples, max_length, max_table_samples). Time
  // and memory are linear in the samples and in the length (60 000 samples: ~30 ms).
  // Samples must be in time order (t non-decreasing). The table step is table_step
  // adjusted so that it divides the length (table_step() returns the step used).
  // How: src/core/path_fit.cpp.
  static Path fit(const std::vector<DemoSample>& demo, const FitOptions& options);

  bool empty() const { return samples_.empty(); }
  double length() const { return length_; }
  bool closed() const { return closed_; }
  double table_step() const { return table_step_; }

  // Maps s into the path's domain: clamp to [0, L] (open) or wrap into [0, L) (closed).
  // NaN maps to 0. An empty path returns 0.
  double normalise(double s) const;

  // Position and frame at arc length s (normalised first). O(1), no allocation, never
  // NaN for finite tables. An empty path gives the default Frame.
  void evaluate(double s, Frame& out) const;
  Eigen::Vector3d position(double s) const;

  // Arc length of the point of the path closest to x, searched within
  // [s_guess - window, s_guess + window] (warm-started tracking). O(window / step) at
  // worst, O(1) when tracking. The search descends the distance from s_guess to the
  // first local minimum, so where the path passes close to itself (a V, a corner with a
  // small radius) it stays on the branch it tracks instead of jumping to another one
  // that is nearer ("Euclidean distance singularities"); on a path with one minimum in
  // the window this is the closest point in the window. The result is clamped to the
  // window and, on open paths, to [0, L]. Non-finite x returns normalise(s_guess).
  double project_local(const Eigen::Vector3d& x, double s_guess, double window) const;
  // Arc length of the closest point over the whole path ((re)initialisation, and every
  // tick while the clutch is open): the exact nearest table sample (nearest_sample),
  // refined on the two segments beside it. O(log N) for a point near the path.
  double project_global(const Eigen::Vector3d& x) const;
  // Index of the table sample nearest x over the whole path, exactly as a scan of every
  // distinct sample would find it (a closed path's last sample is its first), ties to the
  // lower index; 0 for an empty path or a non-finite x. A branch-and-bound search of a
  // hierarchy of bounding spheres built with the table: it visits O(log N) nodes for a
  // point near the path, more for one equidistant from many parts of it (at worst all).
  long nearest_sample(const Eigen::Vector3d& x) const;

  // The sampled arc-length table (equally spaced in s, first at 0, last at length).
  struct Sample {
    double s;
    Eigen::Vector3d position, e_t, e_n;
  };
  const std::vector<Sample>& samples() const { return samples_; }

  // The fitted spline, enough to rebuild it: cubic B-spline in its own parameter u,
  // position and axis control points on one knot vector, and u at equally spaced s.
  struct Spline {
    int degree = 3;
    std::vector<double> knots;
    std::vector<Eigen::Vector3d> control_positions, control_axes;
    std::vector<double> u_of_s;  // u at s = k * length / (size - 1)
  };
  const Spline& spline() const { return spline_; }

  // Path file (JSON): spline, table and metadata written by to_json; from_json
  // validates sizes, finiteness, orthonormal frames and monotonic s, and throws PathError.
  // from_json keeps the stored table as it is (evaluation is bitwise the same as the
  // writer's) and checks the spline against it (arc length, u_of_s, positions).
  // Format: src/core/path_json.cpp. A path without a spline writes "spline": null.
  nlohmann::json to_json() const;
  static Path from_json(const nlohmann::json& j);

  // Rebuilds the table from a spline at table_step (adjusted to divide the length);
  // `length` must agree with the spline's arc length within 1e-6 of it, a non-empty
  // u_of_s with the recomputed one. Throws PathError.
  static Path from_spline(const Spline& spline, double length, bool closed, double table_step);
  // Builds a path directly from a sampled table (the message's samples); validates it
  // (at least 2 samples, finite, s from 0 strictly increasing and equally spaced, unit and
  // orthogonal e_t, e_n within 1e-6, chords no longer than the arc, a closed path's last
  // sample equal to its first). The spline stays empty. Throws PathError.
  static Path from_samples(std::vector<Sample> samples, bool closed);

 private:
  // The table builder shared by fit and from_spline: samples the spline at equal arc
  // length, fills u_of_s (one entry per knot span + 1), rejects an axis whose
  // |cos| to the tangent exceeds max_axis_tangent_cos (> 1: never, any normal is taken).
  static Path sample_spline(Spline spline, bool closed, double table_step,
                            double max_axis_tangent_cos);
  // Table sample j (closed paths: j taken modulo the number of intervals).
  const Sample& sample_wrapped(long j) const;
  // Closest point to x on the Hermite segment between samples j and j + 1.
  void closest_on_segment(long j, const Eigen::Vector3d& x, double& tau, double& d2) const;
  // Best point on the segments beside sample j that lie in [lo, hi]; unwrapped s.
  double refine_near(long j, long lo, long hi, const Eigen::Vector3d& x) const;
  // Builds sphere_tree_ over the distinct samples; called by every builder of the table.
  void build_sphere_tree();
  std::int32_t build_spheres(std::int32_t first, std::int32_t last);

  // One node of the bounding-sphere hierarchy: samples [first, last] lie within radius of
  // centre (the radius is inflated so that rounding never prunes the nearest sample);
  // left < 0 for a leaf, else the children are nodes left and right, halving the range.
  struct Sphere {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double radius = 0;
    std::int32_t first = 0, last = 0, left = -1, right = -1;
  };
  static constexpr std::int32_t kSphereLeaf = 8;  // at most this many samples in a leaf
  // The search's stack holds at most depth + 1 nodes; a balanced tree over 2^31 samples
  // in leaves of 8 is 28 deep.
  static constexpr int kSphereStack = 64;
  std::vector<Sphere> sphere_tree_;  // node 0 is the root

  std::vector<Sample> samples_;
  Spline spline_;
  double length_ = 0;
  double table_step_ = 0;
  double inv_step_ = 0;
  bool closed_ = false;
};

}  // namespace avf::path
