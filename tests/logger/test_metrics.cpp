// Trial metrics (common/logger metrics.hpp) against hand-computed values.
#include "avf/logger/metrics.hpp"

#include <gtest/gtest.h>

#include "logger_test_util.hpp"

namespace avf::logger {
namespace {

using test::circle_path;
using test::straight_path;

TEST(Quantiles, MatchNumpyLinearInterpolation) {
  // numpy.percentile([1, 2, 3, 4], [25, 50, 75]) = [1.75, 2.5, 3.25]
  const auto s = describe({4, 1, 3, 2});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.q1, 1.75);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.q3, 3.25);
  EXPECT_DOUBLE_EQ(s.iqr, 1.5);
  EXPECT_DOUBLE_EQ(s.max, 4);
  EXPECT_DOUBLE_EQ(s.min, 1);
  const auto one = describe({7});
  EXPECT_DOUBLE_EQ(one.median, 7);
  EXPECT_DOUBLE_EQ(one.iqr, 0);
  EXPECT_EQ(describe({}).count, 0u);
}

MetricsReference straight_reference() {
  MetricsReference r;
  r.path = straight_path();
  r.plane_normal = Eigen::Vector3d::UnitZ();
  return r;
}

// Tip on the straight path with in-plane offsets 1..5 mm (cycled), some lift along the
// plane normal that must not count, and off-contact samples far away that must not count.
TEST(TrackingError, StraightPathKnownOffsets) {
  std::vector<TrialSample> samples;
  const double offsets[] = {1e-3, 2e-3, 3e-3, 4e-3, 5e-3};
  for (int k = 0; k < 1000; ++k) {
    TrialSample s;
    s.t = k * 1e-3;
    const double x = 0.01 + k * 1.5e-4;
    s.p_tip = {x, offsets[k % 5] * (k % 2 ? 1 : -1), 2e-4 * (k % 3)};  // sign alternates, z lift ignored
    s.in_contact = true;
    samples.push_back(s);
  }
  for (int k = 0; k < 200; ++k) {  // lifted: not part of the tracking error
    TrialSample s;
    s.t = 1.0 + k * 1e-3;
    s.p_tip = {0.1, 0.05, 0.02};
    s.in_contact = false;
    samples.push_back(s);
  }
  const auto m = compute_trial_metrics(samples, straight_reference(), {});
  EXPECT_EQ(m.samples, 1200u);
  EXPECT_EQ(m.contact_samples, 1000u);
  ASSERT_EQ(m.tracking_error.count, 1000u);
  // 200 of each offset: mean 3 mm, median 3 mm, q1 2 mm, q3 4 mm, max 5 mm.
  EXPECT_NEAR(m.tracking_error.mean, 3e-3, 1e-9);
  EXPECT_NEAR(m.tracking_error.median, 3e-3, 1e-9);
  EXPECT_NEAR(m.tracking_error.iqr, 2e-3, 1e-9);
  EXPECT_NEAR(m.tracking_error.max, 5e-3, 1e-9);
  EXPECT_TRUE(m.marks.empty());  // no targets given
}

TEST(TrackingError, CirclePathRadialOffset) {
  MetricsReference r;
  r.path = circle_path(0.05);
  r.plane_normal = Eigen::Vector3d::UnitZ();
  std::vector<TrialSample> samples;
  for (int k = 0; k < 720; ++k) {
    const double a = k * M_PI / 360;
    const double radius = 0.05 + (k % 2 ? 1.5e-3 : -0.5e-3);  // outside 1.5 mm, inside 0.5 mm
    TrialSample s;
    s.t = k * 1e-3;
    s.p_tip = {radius * std::cos(a), radius * std::sin(a), 1e-3};
    s.in_contact = true;
    samples.push_back(s);
  }
  const auto m = compute_trial_metrics(samples, r, {});
  EXPECT_NEAR(m.tracking_error.mean, 1.0e-3, 2e-6);
  EXPECT_NEAR(m.tracking_error.max, 1.5e-3, 2e-6);
  EXPECT_NEAR(m.tracking_error.median, 1.0e-3, 2e-6);  // half 0.5, half 1.5: midpoint
  EXPECT_NEAR(m.tracking_error.iqr, 1.0e-3, 2e-6);
}

// Forces projected on the path frame: e_n = z, e_b = -y on the straight path.
TEST(Forces, ProjectedOnKnownFrame) {
  std::vector<TrialSample> samples;
  for (int k = 0; k < 400; ++k) {
    TrialSample s;
    s.t = k * 1e-3;
    s.p_tip = {0.02 + k * 1e-4, 1e-3, 0};
    const double sign = k % 2 ? 1.0 : -1.0;
    s.f_h = {5.0, sign * 0.6, -sign * 0.8};  // tangential 5 N ignored; |f_b| = 0.6, |f_n| = 0.8
    s.in_contact = k % 4 != 0;               // forces count with and without contact
    samples.push_back(s);
  }
  const auto m = compute_trial_metrics(samples, straight_reference(), {});
  EXPECT_NEAR(m.force_n_mean_abs, 0.8, 1e-12);
  EXPECT_NEAR(m.force_b_mean_abs, 0.6, 1e-12);
}

TEST(Forces, CircleFrameRotatesWithThePath) {
  MetricsReference r;
  r.path = circle_path(0.05);
  r.plane_normal = Eigen::Vector3d::UnitZ();
  std::vector<TrialSample> samples;
  for (int k = 0; k < 360; ++k) {
    const double a = k * M_PI / 180;
    TrialSample s;
    s.p_tip = {0.05 * std::cos(a), 0.05 * std::sin(a), 0};
    // Radial outward force 2 N: e_b = e_t x z points radially outward on a CCW circle.
    s.f_h = {2 * std::cos(a), 2 * std::sin(a), 0.5};
    s.t = k * 1e-3;
    samples.push_back(s);
  }
  const auto m = compute_trial_metrics(samples, r, {});
  EXPECT_NEAR(m.force_b_mean_abs, 2.0, 1e-4);
  EXPECT_NEAR(m.force_n_mean_abs, 0.5, 1e-4);
}

// Appends a contact episode of `ms` samples at 1 kHz at `p`, preceded by 50 ms lifted.
void press(std::vector<TrialSample>& s, const Eigen::Vector3d& p, int ms, double& t) {
  for (int k = 0; k < 50; ++k, t += 1e-3) s.push_back({t, p + Eigen::Vector3d(0, 0, 0.01), Eigen::Vector3d::Zero(), false});
  for (int k = 0; k < ms; ++k, t += 1e-3) s.push_back({t, p, Eigen::Vector3d::Zero(), true, 2.0});
}

TEST(TargetError, BinormalComponentAtEachMark) {
  auto r = straight_reference();
  r.targets = {{0.05, 0, 0}, {0.10, 0, 0}, {0.15, 0, 0}};
  std::vector<TrialSample> s;
  double t = 0;
  press(s, {0.05, 1e-3, 0}, 200, t);           // x_b = (p - c) . (-y) = -1 mm
  press(s, {0.10 + 1e-3, -2e-3, 0}, 200, t);   // tangential 1 mm does not count: +2 mm
  press(s, {0.15, 0.5e-3, 0}, 200, t);          // -0.5 mm
  press(s, {0.12, 0.03, 0}, 200, t);            // 30 mm from any target: no mark
  const auto m = compute_trial_metrics(s, r, {});
  ASSERT_EQ(m.marks.size(), 3u);
  EXPECT_EQ(m.targets_marked, 3u);
  EXPECT_EQ(m.marks[0].target, 0);
  EXPECT_EQ(m.marks[1].target, 1);
  EXPECT_EQ(m.marks[2].target, 2);
  EXPECT_NEAR(m.marks[0].error_b, -1e-3, 1e-12);
  EXPECT_NEAR(m.marks[1].error_b, 2e-3, 1e-12);
  EXPECT_NEAR(m.marks[2].error_b, -0.5e-3, 1e-12);
  EXPECT_NEAR(m.target_error_b_abs.mean, 3.5e-3 / 3, 1e-12);
  EXPECT_NEAR(m.target_error_b_abs.median, 1e-3, 1e-12);
  EXPECT_NEAR(m.target_error_b_abs.max, 2e-3, 1e-12);
  // Signed: sorted [-1, -0.5, 2] mm -> q1 -0.75, q3 0.75.
  EXPECT_NEAR(m.target_error_b.iqr, 1.5e-3, 1e-12);
  const auto rows = m.rows();
  auto find = [&](const std::string& n) {
    for (const auto& row : rows) if (row.name == n) return row.value;
    ADD_FAILURE() << "no metric " << n;
    return 0.0;
  };
  EXPECT_NEAR(find("target_error_b_mean_abs"), 3.5e-3 / 3, 1e-12);
  EXPECT_EQ(find("marks"), 3);
  EXPECT_NEAR(find("mark_1_error_b"), 2e-3, 1e-12);
}

TEST(TargetError, MarkPositionIsTheOnsetWindowAndShortBreaksAreOneMark) {
  auto r = straight_reference();
  r.targets = {{0.10, 0, 0}};
  std::vector<TrialSample> s;
  double t = 0;
  for (int k = 0; k < 50; ++k, t += 1e-3) s.push_back({t, {0.1, 0, 0.01}, {}, false});
  // 100 ms at y = -1 mm (the press), then sliding away to y = -6 mm: the mark is the press.
  for (int k = 0; k < 100; ++k, t += 1e-3) s.push_back({t, {0.1, -1e-3, 0}, {}, true, 2.0});
  for (int k = 0; k < 5; ++k, t += 1e-3) s.push_back({t, {0.1, -1e-3, 0}, {}, false});  // 5 ms break < 20 ms debounce
  for (int k = 0; k < 300; ++k, t += 1e-3) s.push_back({t, {0.1, -1e-3 - 5e-3 * k / 300.0, 0}, {}, true, 2.0});
  MetricsOptions o;
  o.mark_window_s = 0.0995;  // exactly the first 100 samples at 1 kHz
  const auto m = compute_trial_metrics(s, r, o);
  ASSERT_EQ(m.marks.size(), 1u);
  EXPECT_NEAR(m.marks[0].error_b, 1e-3, 1e-12);
  // A break longer than the debounce makes a second episode, whose onset (y = -1 mm + drift)
  // is still within the capture radius: two marks.
  o.contact_debounce_s = 0.001;
  EXPECT_EQ(compute_trial_metrics(s, r, o).marks.size(), 2u);
}

TEST(TargetError, ABrushIsNoMarkAndTheMarkIsWhereThePressBegins) {
  auto r = straight_reference();
  r.targets = {{0.10, 0, 0}};
  std::vector<TrialSample> s;
  double t = 0;
  for (int k = 0; k < 50; ++k, t += 1e-3) s.push_back({t, {0.1, 0, 0.01}, {}, false});
  // A brush 4 mm beside the centre (0.2 N), lifted, then a touch 3 mm beside it that
  // slides to 0.5 mm and presses there (2 N).
  for (int k = 0; k < 80; ++k, t += 1e-3) s.push_back({t, {0.1, -4e-3, 0}, {}, true, 0.2});
  for (int k = 0; k < 50; ++k, t += 1e-3) s.push_back({t, {0.1, -4e-3, 1e-3}, {}, false});
  for (int k = 0; k < 100; ++k, t += 1e-3) s.push_back({t, {0.1, -3e-3 + 2.5e-3 * k / 100.0, 0}, {}, true, 0.5});
  for (int k = 0; k < 300; ++k, t += 1e-3) s.push_back({t, {0.1, -0.5e-3, 0}, {}, true, 2.0});
  MetricsOptions o;
  const auto m = compute_trial_metrics(s, r, o);
  ASSERT_EQ(m.marks.size(), 1u);
  EXPECT_EQ(m.touches, 1u);
  EXPECT_NEAR(m.marks[0].error_b, 0.5e-3, 1e-12);  // e_b = -y
  // Without a press force every contact episode marks from its onset: two marks, the
  // brush at +4 mm and the touch at about +1.76 mm (the mean of its first 0.1 s, sliding
  // from 3 mm toward 0.5 mm).
  o.mark_press_force = 0;
  const auto all = compute_trial_metrics(s, r, o);
  ASSERT_EQ(all.marks.size(), 2u);
  EXPECT_EQ(all.touches, 0u);
  EXPECT_NEAR(all.marks[0].error_b, 4e-3, 1e-12);
  EXPECT_NEAR(all.marks[1].error_b, 1.7625e-3, 1e-4);
  o.mark_press_force = -1;
  EXPECT_THROW(compute_trial_metrics(s, r, o), std::invalid_argument);
}

TEST(Metrics, RowsAreFiniteAndNamed) {
  std::vector<TrialSample> s{{0, {0.05, 1e-3, 0}, {0, 1, 1}, true}};
  const auto rows = compute_trial_metrics(s, straight_reference(), {}).rows();
  bool has_mean = false;
  for (const auto& r : rows) {
    EXPECT_TRUE(std::isfinite(r.value)) << r.name;
    EXPECT_FALSE(r.unit.empty()) << r.name;
    has_mean |= r.name == "tracking_error_mean";
  }
  EXPECT_TRUE(has_mean);
}

TEST(Metrics, RejectsEmptyPathAndBadOptions) {
  MetricsReference r;
  EXPECT_THROW(compute_trial_metrics({}, r, {}), std::invalid_argument);
  MetricsOptions o;
  o.mark_capture_radius = 0;
  EXPECT_THROW(compute_trial_metrics({}, straight_reference(), o), std::invalid_argument);
}

TEST(PlaneNormal, FittedFromACircleAgreesWithTheToolAxis) {
  const auto n = fit_plane_normal(circle_path(0.05));
  EXPECT_NEAR(n.z(), 1.0, 1e-9);
  const auto line = fit_plane_normal(straight_path());  // no plane: the mean e_n
  EXPECT_NEAR(line.z(), 1.0, 1e-9);
}

}  // namespace
}  // namespace avf::logger
