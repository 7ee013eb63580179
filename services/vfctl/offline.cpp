#include "offline.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "avf/core/config.hpp"
#include "avf/core/csv.hpp"
#include "avf/core/escape.hpp"
#include "avf/emg/clutch_decision.hpp"
#include "avf/emg/offline.hpp"
#include "avf/fixture/virtual_fixture.hpp"
#include "avf/path/library.hpp"
#include "avf/path/path.hpp"

#ifndef AVF_DEFAULT_ESTIMATOR_CONFIGS
#define AVF_DEFAULT_ESTIMATOR_CONFIGS ""
#endif

namespace avf::vfctl {

namespace {

constexpr int kOk = 0, kFailure = 1;

// A demonstration file: 1 000 000 samples (FitOptions::max_samples) at full double
// precision are ~160 MB.
constexpr std::size_t kMaxDemonstrationBytes = std::size_t{256} << 20;

// What a replayed trajectory row may hold (issue 15: gamma = 5 and f = 1e300 were
// replayed). A value outside is a unit or column mistake, refused with its line.
struct TrajectoryBounds {
  double max_force = 200.0;    // |f| [N]: robot_driver.hand_wrench.max_force's default (the driver rejects more)
  double max_speed = 5.0;      // |v| [m/s]: no hand-guided tool moves this fast
  double max_position = 10.0;  // |x| [m] from the base: a workspace is about a metre
  double max_time = 1e9;       // |t| [s]: nanosecond stamps stay within 64 bits
};

// Checks every row before any is replayed; throws naming the file, line and column.
void check_trajectory(const csv::Table& traj, const std::size_t (&c)[11], const std::filesystem::path& file) {
  const TrajectoryBounds b;
  const std::string name = escaped(file.string(), 240);
  auto at = [&](std::size_t k, const char* column) {
    return name + ": line " + std::to_string(traj.lines[k]) + ", column '" + column + "': ";
  };
  auto num = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return std::string(buf);
  };
  double last_t = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < traj.rows.size(); ++k) {
    const auto& r = traj.rows[k];
    const double t = r[c[0]];
    if (std::abs(t) > b.max_time) throw std::runtime_error(at(k, "t") + num(t) + " s is beyond +-1e9 s");
    if (t < last_t) {
      throw std::runtime_error(at(k, "t") + "time goes backwards (" + num(t) + " s after " + num(last_t) +
                               " s): rows must be in time order");
    }
    last_t = t;
    const Eigen::Vector3d x(r[c[1]], r[c[2]], r[c[3]]), v(r[c[4]], r[c[5]], r[c[6]]), f(r[c[7]], r[c[8]], r[c[9]]);
    if (x.stableNorm() > b.max_position) {
      throw std::runtime_error(at(k, "x,y,z") + "the tool is " + num(x.stableNorm()) + " m from the base, more than " +
                               num(b.max_position) + " m (positions are in metres)");
    }
    if (v.stableNorm() > b.max_speed) {
      throw std::runtime_error(at(k, "vx,vy,vz") + "|v| = " + num(v.stableNorm()) + " m/s, more than " + num(b.max_speed) +
                               " m/s (velocities are in m/s)");
    }
    if (f.stableNorm() > b.max_force) {
      throw std::runtime_error(at(k, "fx,fy,fz") + "|f| = " + num(f.stableNorm()) + " N, more than " + num(b.max_force) +
                               " N, the hand force robot-driver accepts (robot_driver.hand_wrench.max_force)");
    }
    const double gamma = r[c[10]];
    if (!(gamma >= 0 && gamma <= 1)) {
      throw std::runtime_error(at(k, "gamma") + num(gamma) + " is outside [0, 1] (gamma is the normalised activation)");
    }
  }
}

std::string iso_now() {
  const auto t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

void write_atomically(const std::filesystem::path& file, const std::string& text) {
  const auto tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw std::runtime_error(file.string() + ": cannot write");
  }
  std::filesystem::rename(tmp, file);
}

}  // namespace

int path_fit(const PathFitOptions& o) {
  const auto& demo_file = o.demo_file;
  const auto& options = o.fit;
  try {
    options.validate();
    // Bounded before the fit (issue 15): the file's size, and one row more than the fit
    // takes, so that a longer demonstration is refused by the fit naming max_samples.
    const auto table = csv::read(demo_file, {"t", "x", "y", "z", "ax", "ay", "az"},
                                 {.max_bytes = kMaxDemonstrationBytes, .max_rows = options.max_samples + 1});
    const std::size_t ct = table.column("t"), cx = table.column("x"), cy = table.column("y"),
                      cz = table.column("z"), cax = table.column("ax"), cay = table.column("ay"),
                      caz = table.column("az");
    std::vector<path::DemoSample> demo(table.rows.size());
    for (std::size_t k = 0; k < demo.size(); ++k) {
      const auto& r = table.rows[k];
      demo[k].t = r[ct];
      demo[k].position = {r[cx], r[cy], r[cz]};
      demo[k].axis = {r[cax], r[cay], r[caz]};
    }
    const auto start = std::chrono::steady_clock::now();
    const auto fitted = path::Path::fit(demo, options);
    const double fit_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    auto j = fitted.to_json();
    j["metadata"] = {{"name", o.name.empty() ? demo_file.stem().string() : o.name},
                     {"created", iso_now()},
                     {"demonstration", demo_file.string()},
                     {"demonstration_samples", demo.size()},
                     {"fit", {{"resample_step", options.resample_step},
                              {"smoothing_length", options.smoothing_length},
                              {"table_step", options.table_step},
                              {"closed", options.closed}}}};
    write_atomically(o.out_file, j.dump(1));
    std::cout << o.out_file.string() << ": length " << fitted.length() << " m, "
              << fitted.samples().size() << " table samples, fitted from " << demo.size()
              << " samples in " << fit_ms << " ms\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "vfctl path fit: " << e.what() << "\n";
    return kFailure;
  }
}

std::filesystem::path default_estimator_config() {
  std::stringstream ss(AVF_DEFAULT_ESTIMATOR_CONFIGS);
  std::string candidate;
  while (std::getline(ss, candidate, ':')) {
    if (!candidate.empty() && std::filesystem::exists(candidate)) return candidate;
  }
  return {};
}

int fixture_replay(const ReplayOptions& o) {
  try {
    fixture::FixtureParams params;
    if (!o.params_file.empty()) {
      const auto j = config::read_json_file(o.params_file);
      if (j.is_object() && j.contains("gamma_threshold")) {
        // The replay once opened the clutch at its own fixed threshold; a file written
        // for that learns where the clutch parameters are now, not just "unknown key".
        throw config::ConfigError(
            o.params_file.string(),
            {{"gamma_threshold", "no longer read: the clutch is decided as intent-estimator decides it, "
                                 "from intent.processing.threshold_open, threshold_close and min_dwell_s "
                                 "of --estimator-config"}});
      }
      config::bind_or_throw(j, o.params_file.parent_path(), o.params_file.string(),
                            [&](config::Section& top) { params.declare(top); });
    }
    // The live clutch: intent-estimator's decision with its configured parameters.
    const auto estimator_config = o.estimator_config.empty() ? default_estimator_config() : o.estimator_config;
    if (estimator_config.empty()) {
      throw std::runtime_error("no intent-estimator configuration found (looked in " +
                               std::string(AVF_DEFAULT_ESTIMATOR_CONFIGS) +
                               "); name one with --estimator-config FILE");
    }
    const emg::ClutchParams clutch_params = emg::load_pipeline_params(estimator_config).processing.clutch();
    emg::ClutchDecision clutch;
    clutch.configure(clutch_params);

    fixture::VirtualFixture vf;
    vf.configure(params);
    const auto p = path::Path::from_json(path::read_path_json(o.path_file));
    vf.set_path(&p);
    const auto traj = csv::read(o.traj_file, {"t", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "gamma"});
    std::size_t c[11];
    const char* names[11] = {"t", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "gamma"};
    for (int k = 0; k < 11; ++k) c[k] = traj.column(names[k]);
    check_trajectory(traj, c, o.traj_file);  // every row, before any is replayed
    std::vector<std::vector<double>> rows;
    rows.reserve(traj.rows.size());
    fixture::FixtureInput in;
    fixture::FixtureOutput out;
    std::size_t open_rows = 0;
    for (const auto& r : traj.rows) {
      in.stamp_ns = static_cast<std::int64_t>(std::llround(r[c[0]] * 1e9));
      in.x = {r[c[1]], r[c[2]], r[c[3]]};
      in.x_dot = {r[c[4]], r[c[5]], r[c[6]]};
      in.f_h = {r[c[7]], r[c[8]], r[c[9]]};
      in.gamma = r[c[10]];
      // A recorded gamma is always usable (calibrated, warmed up, never stale): only the
      // thresholds and the dwell decide, on the trajectory's own clock.
      in.clutch_open = clutch.update(in.stamp_ns, in.gamma, true);
      open_rows += in.clutch_open ? 1 : 0;
      in.enabled = true;
      vf.update(in, out);
      rows.push_back({r[c[0]], out.s, out.s_dot, out.frame.position.x(), out.frame.position.y(),
                      out.frame.position.z(), out.deviation[0], out.deviation[1], out.deviation[2],
                      out.delta_n, out.delta_b, out.f_ve.x(), out.f_ve.y(), out.f_ve.z(),
                      out.f_ve_tnb[0], out.f_ve_tnb[1], out.f_ve_tnb[2], out.engaged ? 1.0 : 0.0,
                      static_cast<double>(out.state), in.clutch_open ? 1.0 : 0.0});
    }
    csv::write(o.out_file, {"t", "s", "sdot", "xd_x", "xd_y", "xd_z", "dev_t", "dev_n", "dev_b",
                            "delta_n", "delta_b", "f_x", "f_y", "f_z", "f_t", "f_n", "f_b", "engaged",
                            "clutch", "clutch_open"},
               rows);
    std::cout << o.out_file.string() << ": " << rows.size() << " ticks replayed; clutch of "
              << estimator_config.string() << " (opens at gamma >= " << clutch_params.threshold_open
              << ", closes below " << clutch_params.threshold_close << ", dwell " << clutch_params.min_dwell_s
              << " s): open in " << open_rows << " ticks, " << clutch.transitions() << " transitions\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "vfctl fixture replay: " << e.what() << "\n";
    return kFailure;
  }
}

int emg_process(const EmgProcessOptions& o) {
  try {
    const auto s = emg::process_emg_csv(o.in, o.config, o.out);
    std::cout << o.out.string() << ": " << s.samples << " samples (" << s.input_format << "), "
              << (s.calibrated ? "calibrated" : "not calibrated: clutch closed") << ", clutch open "
              << 100.0 * s.clutch_open_fraction << " % of the time, " << s.clutch_transitions
              << " transitions, processing delay " << 1e3 * s.processing_delay_s << " ms\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "vfctl emg process: " << e.what() << "\n";
    return kFailure;
  }
}

}  // namespace avf::vfctl
