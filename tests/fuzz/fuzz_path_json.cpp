// libFuzzer target: the path file (common/path/path.hpp, Path::from_json), what `vfctl
// path import`, the path library and path-server read.
//
// Input: the JSON text of a path file. Seeds (corpus/path_json/): the project's task
// curves and fitted demonstrations written by make_fuzz_seeds at coarse table steps
// (open, closed, with and without a spline), so they stay a few KB.
//
// Properties checked for a path from_json accepts (path.hpp promises each):
//   * evaluate() is never NaN for a finite table, the frame is orthonormal within 1e-6;
//   * project_global() and project_local() return an arc length in [0, L];
//   * nearest_sample() is the nearest distinct table sample a scan finds (ties to the
//     lower index), at points near the path, off it and far from it;
//   * to_json() of it reads back (from_json) and evaluates bit for bit the same.
// The text is read by config::read_json_file, as the library and vfctl read a path file.
// Expected errors: config::ConfigError (not JSON), PathError (from_json). Anything else
// escapes and is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>

#include "avf/core/config.hpp"
#include "avf/path/path.hpp"
#include "fuzz_util.hpp"

namespace {

using avf::path::Frame;
using avf::path::Path;

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

void check_path(const Path& p) {
  const double L = p.length();
  AVF_FUZZ_CHECK(std::isfinite(L) && L > 0, "a path of length " + std::to_string(L));
  Frame f;
  for (double u : {0.0, 0.25, 0.5, 0.999, 1.0, -0.5, 1.5}) {
    p.evaluate(u * L, f);
    AVF_FUZZ_CHECK(finite(f.position) && finite(f.e_t) && finite(f.e_n) && finite(f.e_b),
                   "evaluate(" + std::to_string(u * L) + ") is not finite");
    AVF_FUZZ_CHECK(std::abs(f.e_t.norm() - 1) < 1e-6 && std::abs(f.e_n.norm() - 1) < 1e-6 &&
                       std::abs(f.e_t.dot(f.e_n)) < 1e-6,
                   "evaluate(" + std::to_string(u * L) + ") frame is not orthonormal");
  }
  p.evaluate(0.3 * L, f);
  const Eigen::Vector3d x = f.position + 1e-3 * f.e_n;
  const double s_global = p.project_global(x);
  AVF_FUZZ_CHECK(s_global >= 0 && s_global <= L, "project_global outside [0, L]");
  const double s_local = p.project_local(x, 0.3 * L, 0.1 * L);
  AVF_FUZZ_CHECK(s_local >= 0 && s_local <= L, "project_local outside [0, L]");

  const auto& table = p.samples();
  const long last = static_cast<long>(table.size()) - (p.closed() ? 2 : 1);
  const Eigen::Vector3d far = table[0].position + Eigen::Vector3d(0.3, -0.2, 0.1);
  for (const Eigen::Vector3d& y : {x, Eigen::Vector3d(f.position + 0.05 * f.e_b), far}) {
    long best = 0;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (long j = 0; j <= last; ++j) {
      const double d2 = (table[static_cast<std::size_t>(j)].position - y).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = j;
      }
    }
    AVF_FUZZ_CHECK(p.nearest_sample(y) == best, "nearest_sample is not the nearest table sample");
  }

  // Written and read back: bit for bit the same evaluation.
  const Path q = Path::from_json(nlohmann::json::parse(p.to_json().dump()));
  AVF_FUZZ_CHECK(q.length() == L && q.samples().size() == p.samples().size(),
                 "the path read back differs in length or table size");
  Frame g;
  for (double u : {0.0, 0.1234, 0.5, 0.87, 1.0}) {
    p.evaluate(u * L, f);
    q.evaluate(u * L, g);
    AVF_FUZZ_CHECK(f.position == g.position && f.e_t == g.e_t && f.e_n == g.e_n,
                   "the path read back evaluates differently at s = " + std::to_string(u * L));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Read as the loaders read a path file (library, vfctl path import/replay).
  nlohmann::json j;
  try {
    j = avf::config::read_json_file(avf::fuzz::scratch_file("input.path.json", std::span(data, size)));
  } catch (const avf::config::ConfigError& e) {
    avf::fuzz::check_message(e.what());
    return 0;
  }
  Path p;
  try {
    p = Path::from_json(j);
  } catch (const avf::path::PathError& e) {
    avf::fuzz::check_message(e.what());
    return 0;
  }
  check_path(p);
  return 0;
}
