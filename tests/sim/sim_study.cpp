// The simulated surgeon over several seeds, in process (surgeon_loop.hpp, no DDS):
// Tasks 1-3 free and with the fixture, same seed in both conditions; prints per seed and
// the paired comparison. A harness that prints its figures, not a test:
//   avf_sim_study [seeds=5] [first_seed=1] [skill=0.5] [tasks=123]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "surgeon_loop.hpp"

using namespace avf::sim;

namespace {

double mean_abs_b(const testing::LoopResult& r) {
  double s = 0;
  for (const auto& m : r.marks) s += std::abs(m.binormal_error);
  return r.marks.empty() ? NAN : s / static_cast<double>(r.marks.size());
}

}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 5;
  const int first = argc > 2 ? std::atoi(argv[2]) : 1;
  const double skill = argc > 3 ? std::atof(argv[3]) : 0.5;
  const std::string tasks = argc > 4 ? argv[4] : "123";
  for (char tc : tasks) {
    const int k = tc - '0';
    const auto def = testing::task(k);
    int better = 0, n = 0;
    double sum_free = 0, sum_vf = 0;
    for (int i = 0; i < seeds; ++i) {
      SurgeonParams p;
      p.seed = static_cast<std::uint64_t>(first + i);
      p.skill = skill;
      p.pedal_on_path = true;
      if (const char* v = std::getenv("AVF_STUDY_PLACE")) p.motion.placement_tolerance = std::atof(v);
      if (const char* v = std::getenv("AVF_STUDY_DEADBAND")) p.motion.visual_dead_band = std::atof(v);
      if (const char* v = std::getenv("AVF_STUDY_MAXCORR")) p.motion.visual_max_correction = std::atof(v);
      avf::fixture::FixtureParams fp;
      if (const char* d = std::getenv("AVF_STUDY_DELTA_B")) fp.delta_bar_b = std::atof(d);
      if (const char* kb = std::getenv("AVF_STUDY_K_B")) fp.k_b = std::atof(kb);
      const char* trace = std::getenv("AVF_STUDY_TRACE");  // PREFIX: PREFIX_free.csv, PREFIX_vf.csv
      if (trace) setenv("AVF_SIM_TRACE", (std::string(trace) + "_free.csv").c_str(), 1);
      const auto f = testing::run_trial(def, p, false, 120.0, false, fp);
      if (trace) setenv("AVF_SIM_TRACE", (std::string(trace) + "_vf.csv").c_str(), 1);
      const auto v = testing::run_trial(def, p, true, 120.0, false, fp);
      const double ef = k == 2 ? mean_abs_b(f) : f.mean(), ev = k == 2 ? mean_abs_b(v) : v.mean();
      std::printf("task %d seed %d: free %.3f mm (%.1f s%s) vf %.3f mm (%.1f s%s) %+.0f %%", k, first + i, 1e3 * ef,
                  f.duration_s, f.done ? "" : " NOT DONE", 1e3 * ev, v.duration_s, v.done ? "" : " NOT DONE",
                  100 * (ev - ef) / ef);
      if (k == 3) std::printf("  | marks |x_b| free %.3f vf %.3f mm", 1e3 * mean_abs_b(f), 1e3 * mean_abs_b(v));
      std::printf("  | max hand %.1f N, max f_ve %.1f N\n", v.max_hand_force, v.max_fixture_force);
      if (std::getenv("AVF_STUDY_MARKS")) {
        for (std::size_t m = 0; m < f.marks.size() || m < v.marks.size(); ++m) {
          std::printf("    mark %zu: free b %+.3f in-plane %.3f | vf b %+.3f in-plane %.3f\n", m + 1,
                      m < f.marks.size() ? 1e3 * f.marks[m].binormal_error : NAN,
                      m < f.marks.size() ? 1e3 * f.marks[m].in_plane_error : NAN,
                      m < v.marks.size() ? 1e3 * v.marks[m].binormal_error : NAN,
                      m < v.marks.size() ? 1e3 * v.marks[m].in_plane_error : NAN);
        }
      }
      std::fflush(stdout);
      sum_free += ef;
      sum_vf += ev;
      better += ev < ef;
      ++n;
    }
    std::printf("task %d: mean over %d seeds free %.3f mm, vf %.3f mm (%+.1f %%), vf lower in %d of %d\n", k, n,
                1e3 * sum_free / n, 1e3 * sum_vf / n, 100 * (sum_vf - sum_free) / sum_free, better, n);
  }
  return 0;
}
