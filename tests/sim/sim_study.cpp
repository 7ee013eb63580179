// The simulated surgeon over several seeds, in process (surgeon_loop.hpp, no DDS):
// Tasks 1-3 free and with the fixture, same seed in both conditions; prints per seed and
// the paired comparison. A harness that prints its figures, not a test:
//   avf_sim_study [--marks] [--trace PREFIX] [--plant-seed N] [seeds=5] [first_seed=1] [skill=0.5] [tasks=123]
// --marks prints every mark; --trace writes PREFIX_free.csv and PREFIX_vf.csv (last seed);
// --plant-seed draws the simulated robot's torque noise from another stream (default 1).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "surgeon_loop.hpp"

using namespace avf::sim;

namespace {

int usage(const char* why) {
  std::fprintf(stderr, "avf_sim_study: %s\nusage: avf_sim_study [--marks] [--trace PREFIX] [--plant-seed N] [seeds=5] "
               "[first_seed=1] [skill=0.5 in 0..1] [tasks=123]\n", why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  bool marks = false;
  std::string trace;
  std::int64_t plant_seed = 1;
  std::vector<std::string> pos;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--marks") {
      marks = true;
    } else if (a == "--trace") {
      if (++i >= argc) return usage("--trace needs a prefix");
      trace = argv[i];
    } else if (a == "--plant-seed") {
      if (++i >= argc) return usage("--plant-seed needs a number");
      try {
        plant_seed = std::stoll(argv[i]);
      } catch (const std::exception&) {
        return usage("--plant-seed needs an integer");
      }
    } else {
      pos.push_back(a);
    }
  }
  if (pos.size() > 4) return usage("too many arguments");
  int seeds = 5, first = 1;
  double skill = 0.5;
  std::string tasks = "123";
  try {
    if (pos.size() > 0) seeds = std::stoi(pos[0]);
    if (pos.size() > 1) first = std::stoi(pos[1]);
    if (pos.size() > 2) skill = std::stod(pos[2]);
    if (pos.size() > 3) tasks = pos[3];
  } catch (const std::exception&) {
    return usage("seeds and first_seed must be integers, skill a number");
  }
  if (seeds < 1 || first < 0 || !(skill >= 0 && skill <= 1)) return usage("seeds >= 1, first_seed >= 0, skill in [0, 1]");
  if (tasks.empty() || tasks.find_first_not_of("123") != std::string::npos) return usage("tasks are digits 1-3");
  for (char tc : tasks) {
    const int k = tc - '0';
    const auto def = testing::task(k);
    int better = 0, n = 0;
    double sum_free = 0, sum_vf = 0;
    for (int i = 0; i < seeds; ++i) {
      SurgeonParams p;
      p.seed = static_cast<std::uint64_t>(first + i);
      p.skill = skill;
      p.pedal_on_path = true;  // as sim-operator runs it
      testing::LoopOptions opt;
      opt.plant_seed = plant_seed;
      if (!trace.empty()) opt.trace_file = trace + "_free.csv";
      const auto f = testing::run_trial(def, p, false, opt);
      if (!trace.empty()) opt.trace_file = trace + "_vf.csv";
      const auto v = testing::run_trial(def, p, true, opt);
      const double ef = k == 2 ? f.mean_abs_binormal() : f.mean(), ev = k == 2 ? v.mean_abs_binormal() : v.mean();
      std::printf("task %d seed %d: free %.3f mm (%.1f s%s) vf %.3f mm (%.1f s%s) %+.0f %%", k, first + i, 1e3 * ef,
                  f.duration_s, f.done ? "" : " NOT DONE", 1e3 * ev, v.duration_s, v.done ? "" : " NOT DONE",
                  100 * (ev - ef) / ef);
      if (k == 3)
        std::printf("  | marks |x_b| free %.3f vf %.3f mm", 1e3 * f.mean_abs_binormal(), 1e3 * v.mean_abs_binormal());
      if (k != 2)
        std::printf("  | logger: tracking free %.3f vf %.3f mm", 1e3 * f.logged.tracking_error.mean,
                    1e3 * v.logged.tracking_error.mean);
      if (k != 1)
        std::printf("  | logger: %zu/%zu marks, |x_b| free %.3f vf %.3f mm", f.logged.marks.size(), v.logged.marks.size(),
                    1e3 * f.logged.target_error_b_abs.mean, 1e3 * v.logged.target_error_b_abs.mean);
      std::printf("  | max hand %.1f N, max f_ve %.1f N\n", v.max_hand_force, v.max_fixture_force);
      if (marks) {
        for (std::size_t m = 0; m < f.marks.size() || m < v.marks.size(); ++m) {
          std::printf("    mark %zu: free b %+.3f in-plane %.3f | vf b %+.3f in-plane %.3f\n", m + 1,
                      m < f.marks.size() ? 1e3 * f.marks[m].binormal_error : NAN,
                      m < f.marks.size() ? 1e3 * f.marks[m].in_plane_error : NAN,
                      m < v.marks.size() ? 1e3 * v.marks[m].binormal_error : NAN,
                      m < v.marks.size() ? 1e3 * v.marks[m].in_plane_error : NAN);
        }
        for (std::size_t m = 0; m < f.logged.marks.size() || m < v.logged.marks.size(); ++m) {
          std::printf("    logged mark %zu: free target %d b %+.3f | vf target %d b %+.3f\n", m + 1,
                      m < f.logged.marks.size() ? f.logged.marks[m].target + 1 : 0,
                      m < f.logged.marks.size() ? 1e3 * f.logged.marks[m].error_b : NAN,
                      m < v.logged.marks.size() ? v.logged.marks[m].target + 1 : 0,
                      m < v.logged.marks.size() ? 1e3 * v.logged.marks[m].error_b : NAN);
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
