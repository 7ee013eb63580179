// The path file (common/path/src/path_json.cpp): round trips and malformed files.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "avf/path/path.hpp"
#include "path_test_util.hpp"

namespace avf::path {
namespace {

using namespace avf::path::test;

TEST(PathJson, RoundTripEvaluatesBitwiseEqual) {
  const Path path = helix_path();
  const std::string text = path.to_json().dump();
  const Path back = Path::from_json(nlohmann::json::parse(text));
  ASSERT_EQ(back.samples().size(), path.samples().size());
  EXPECT_EQ(back.length(), path.length());
  EXPECT_EQ(back.table_step(), path.table_step());
  EXPECT_EQ(back.closed(), path.closed());
  EXPECT_EQ(back.spline().knots, path.spline().knots);
  EXPECT_EQ(back.spline().u_of_s, path.spline().u_of_s);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> s_of(-0.01, path.length() + 0.01);
  Frame a, b;
  for (int i = 0; i < 5000; ++i) {
    const double s = s_of(rng);
    path.evaluate(s, a);
    back.evaluate(s, b);
    ASSERT_EQ(a.position, b.position) << s;  // bitwise
    ASSERT_EQ(a.e_t, b.e_t);
    ASSERT_EQ(a.e_n, b.e_n);
    ASSERT_EQ(a.e_b, b.e_b);
    const V x = a.position + V(1e-3, -2e-3, 0.5e-3);
    ASSERT_EQ(path.project_local(x, s, 0.01), back.project_local(x, s, 0.01));
  }
  EXPECT_EQ(back.to_json().dump(), text);
}

TEST(PathJson, TableWithoutSplineRoundTrips) {
  const Path path = v_shape().table(2e-4, false);
  const nlohmann::json j = path.to_json();
  EXPECT_TRUE(j["spline"].is_null());
  const Path back = Path::from_json(nlohmann::json::parse(j.dump()));
  Frame a, b;
  for (int k = 0; k <= 100; ++k) {
    path.evaluate(path.length() * k / 100.0, a);
    back.evaluate(path.length() * k / 100.0, b);
    EXPECT_EQ(a.position, b.position);
  }
}

TEST(PathJson, MalformedFilesAreRejectedWithTheReason) {
  const nlohmann::json good = helix_path().to_json();
  auto expect_rejected = [&](auto edit, const std::string& text) {
    nlohmann::json j = good;
    edit(j);
    const std::string m = error_of([&] { Path::from_json(j); });
    EXPECT_EQ(m.rfind("path file: ", 0), 0u) << m;
    EXPECT_NE(m.find(text), std::string::npos) << m;
  };
  using J = nlohmann::json;
  expect_rejected([](J& j) { j.erase("table"); }, "missing key 'table'");
  expect_rejected([](J& j) { j["table"].erase("e_n"); }, "missing key 'table.e_n'");
  expect_rejected([](J& j) { j.erase("length"); }, "missing key 'length'");
  expect_rejected([](J& j) { j["spline"].erase("knots"); }, "missing key 'spline.knots'");
  expect_rejected([](J& j) { j["version"] = 2; }, "unsupported format version 2");
  expect_rejected([](J& j) { j["format"] = "csv"; }, "'format' must be \"avf-path\"");
  expect_rejected([](J& j) { j["table"]["position"].erase(j["table"]["position"].size() - 1); }, "table arrays differ in size");
  expect_rejected([](J& j) { j["table"]["e_t"][4] = J::array({1.0, 0.0}); }, "table.e_t[4] must be an array of 3 numbers");
  expect_rejected([](J& j) { j["table"]["s"][3] = std::nan(""); }, "table.s[3] is not finite");
  expect_rejected([](J& j) { j["table"]["position"][7][1] = nullptr; }, "table.position[7][1] must be a number");
  expect_rejected([](J& j) { j["spline"]["knots"][9] = std::numeric_limits<double>::infinity(); }, "spline.knots[9] is not finite");
  expect_rejected([](J& j) {
    for (auto& x : j["table"]["e_n"][5]) x = x.get<double>() * 1.01;
  }, "table sample 5: e_n is not a unit vector");
  expect_rejected([](J& j) {
    V t(j["table"]["e_t"][6][0].get<double>(), j["table"]["e_t"][6][1].get<double>(), j["table"]["e_t"][6][2].get<double>());
    V n(j["table"]["e_n"][6][0].get<double>(), j["table"]["e_n"][6][1].get<double>(), j["table"]["e_n"][6][2].get<double>());
    n = (n + 0.01 * t).normalized();
    j["table"]["e_n"][6] = J::array({n.x(), n.y(), n.z()});
  }, "table sample 6: e_t and e_n are not orthogonal");
  expect_rejected([](J& j) { j["table"]["s"][4] = j["table"]["s"][3]; }, "table sample 4: s = ");
  expect_rejected([](J& j) { j["table"]["s"][3] = j["table"]["s"][3].get<double>() + 3e-5; }, "samples are not equally spaced");
  expect_rejected([](J& j) { j["length"] = j["length"].get<double>() * 1.001; }, "does not match the table");
  expect_rejected([](J& j) { j["table_step"] = 1e-4; }, "table_step");
  expect_rejected([](J& j) { j["spline"]["knots"].erase(j["spline"]["knots"].size() - 1); }, "knots need");
  expect_rejected([](J& j) { j["spline"]["degree"] = 2; }, "only cubic B-splines");
  expect_rejected([](J& j) { j["spline"]["control_positions"][10][2] = j["spline"]["control_positions"][10][2].get<double>() + 2e-3; },
                  "spline: its arc length");
  expect_rejected([](J& j) { j["closed"] = "yes"; }, "closed must be true or false");
  EXPECT_EQ(error_of([] { Path::from_json(nlohmann::json::array()); }), "path file: the file does not hold a JSON object");
}

}  // namespace
}  // namespace avf::path
