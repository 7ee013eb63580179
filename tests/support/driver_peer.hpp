// What a test program that plays robot-driver towards fixture-controller publishes: the
// force budget the driver latches at its start, and a straight path for the fixture to
// engage on. Shared by fixture_controller_e2e and bench_control_roundtrip.
#pragma once

#include <string>
#include <vector>

#include "avf/dds/path_msg.hpp"

namespace avf::test {

// A budget like the one robot-driver publishes with configs/robot-driver.json: |f_ve| <=
// 20 N at 500 N/s, commands above 50 N rejected, k <= 40000 N/m, d <= 200 N*s/m, 1 ms.
inline msg::ForceBudget driver_force_budget() {
  msg::ForceBudget b;
  b.source("robot-driver");
  b.f_ve_limit(20.0);
  b.f_ve_rate_limit(500.0);
  b.f_ve_reject(50.0);
  b.period_s(0.001);
  b.tip_mass_min(0.4);
  b.k_max(40000.0);
  b.d_max(200.0);
  return b;
}

// A straight path along +x from the origin, 0.2 m in 0.2 mm steps, the tool along +z:
// e_n = z, e_b = x * z = -y.
inline msg::Path straight_path_msg(const std::string& id, std::uint32_t version) {
  std::vector<path::Path::Sample> samples;
  for (int i = 0; i <= 1000; ++i) {
    samples.push_back({i * 2e-4, Eigen::Vector3d(i * 2e-4, 0, 0), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()});
  }
  msg::Path m;
  dds::path_to_msg(path::Path::from_samples(samples, false), m);
  m.path_id(id);
  m.version(version);
  return m;
}

}  // namespace avf::test
