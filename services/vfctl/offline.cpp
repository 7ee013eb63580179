#include "offline.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iostream>
#include <optional>

#include "avf/config.hpp"
#include "avf/csv.hpp"
#include "avf/emg/offline.hpp"
#include "avf/fixture/virtual_fixture.hpp"
#include "avf/path/path.hpp"

namespace avf::vfctl {

namespace {

constexpr int kOk = 0, kFailure = 1, kUsage = 2;

std::optional<double> positive(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !std::isfinite(v) || v <= 0) return std::nullopt;
  return v;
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

int path_fit(const std::vector<std::string>& args) {
  std::filesystem::path demo_file, out_file;
  std::string name;
  path::FitOptions options;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const auto& a = args[i];
    auto value = [&]() -> std::optional<double> {
      if (i + 1 >= args.size()) return std::nullopt;
      return positive(args[++i]);
    };
    if (a == "-o" && i + 1 < args.size()) {
      out_file = args[++i];
    } else if (a == "--name" && i + 1 < args.size()) {
      name = args[++i];
    } else if (a == "--closed") {
      options.closed = true;
    } else if (a == "--resample-step" || a == "--smoothing" || a == "--table-step") {
      auto v = value();
      if (!v) { std::cerr << "vfctl path fit: " << a << " takes a length in metres > 0\n"; return kUsage; }
      (a == "--resample-step" ? options.resample_step
                              : a == "--smoothing" ? options.smoothing_length : options.table_step) = *v;
    } else if (!a.empty() && a[0] != '-' && demo_file.empty()) {
      demo_file = a;
    } else {
      std::cerr << "vfctl path fit: unknown argument '" << a << "'\n";
      return kUsage;
    }
  }
  if (demo_file.empty() || out_file.empty()) {
    std::cerr << "usage: vfctl path fit DEMO.csv -o PATH.json [--name NAME] [--closed]\n"
                 "       [--resample-step M] [--smoothing M] [--table-step M]\n"
                 "DEMO.csv columns: t,x,y,z,ax,ay,az (s, m, tool axis)\n";
    return kUsage;
  }
  try {
    options.validate();
    const auto table = csv::read(demo_file, {"t", "x", "y", "z", "ax", "ay", "az"});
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
    j["metadata"] = {{"name", name.empty() ? demo_file.stem().string() : name},
                     {"created", iso_now()},
                     {"demonstration", demo_file.string()},
                     {"demonstration_samples", demo.size()},
                     {"fit", {{"resample_step", options.resample_step},
                              {"smoothing_length", options.smoothing_length},
                              {"table_step", options.table_step},
                              {"closed", options.closed}}}};
    write_atomically(out_file, j.dump(1));
    std::cout << out_file.string() << ": length " << fitted.length() << " m, "
              << fitted.samples().size() << " table samples, fitted from " << demo.size()
              << " samples in " << fit_ms << " ms\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "vfctl path fit: " << e.what() << "\n";
    return kFailure;
  }
}

int fixture_replay(const std::vector<std::string>& args) {
  std::filesystem::path path_file, params_file, traj_file, out_file;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const auto& a = args[i];
    if (a == "--path" && i + 1 < args.size()) path_file = args[++i];
    else if (a == "--params" && i + 1 < args.size()) params_file = args[++i];
    else if (a == "-o" && i + 1 < args.size()) out_file = args[++i];
    else if (!a.empty() && a[0] != '-' && traj_file.empty()) traj_file = a;
    else {
      std::cerr << "vfctl fixture replay: unknown argument '" << a << "'\n";
      return kUsage;
    }
  }
  if (path_file.empty() || traj_file.empty() || out_file.empty()) {
    std::cerr << "usage: vfctl fixture replay --path PATH.json [--params PARAMS.json] TRAJ.csv -o OUT.csv\n"
                 "TRAJ.csv columns: t,x,y,z,vx,vy,vz,fx,fy,fz,gamma\n";
    return kUsage;
  }
  try {
    fixture::FixtureParams params;
    double gamma_threshold = 0.5;
    if (!params_file.empty()) {
      const auto j = config::read_json_file(params_file);
      config::bind_or_throw(j, params_file.parent_path(), params_file.string(),
                            [&](config::Section& top) {
                              params.declare(top);
                              top.number("gamma_threshold", gamma_threshold, {.min = 0.0, .max = 1.0},
                                         "", "clutch opens while gamma >= this");
                            });
    }
    fixture::VirtualFixture vf;
    vf.configure(params);
    const auto p = path::Path::from_json(config::read_json_file(path_file));
    vf.set_path(&p);
    const auto traj = csv::read(traj_file, {"t", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "gamma"});
    std::size_t c[11];
    const char* names[11] = {"t", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "gamma"};
    for (int k = 0; k < 11; ++k) c[k] = traj.column(names[k]);
    std::vector<std::vector<double>> rows;
    rows.reserve(traj.rows.size());
    fixture::FixtureInput in;
    fixture::FixtureOutput out;
    double last_t = -std::numeric_limits<double>::infinity();
    for (const auto& r : traj.rows) {
      if (r[c[0]] < last_t) throw std::runtime_error("trajectory time goes backwards at t = " + std::to_string(r[c[0]]));
      last_t = r[c[0]];
      in.stamp_ns = static_cast<std::int64_t>(std::llround(r[c[0]] * 1e9));
      in.x = {r[c[1]], r[c[2]], r[c[3]]};
      in.x_dot = {r[c[4]], r[c[5]], r[c[6]]};
      in.f_h = {r[c[7]], r[c[8]], r[c[9]]};
      in.gamma = r[c[10]];
      in.clutch_open = in.gamma >= gamma_threshold;
      in.enabled = true;
      vf.update(in, out);
      rows.push_back({r[c[0]], out.s, out.s_dot, out.frame.position.x(), out.frame.position.y(),
                      out.frame.position.z(), out.deviation[0], out.deviation[1], out.deviation[2],
                      out.delta_n, out.delta_b, out.f_ve.x(), out.f_ve.y(), out.f_ve.z(),
                      out.f_ve_tnb[0], out.f_ve_tnb[1], out.f_ve_tnb[2], out.engaged ? 1.0 : 0.0,
                      static_cast<double>(out.state)});
    }
    csv::write(out_file, {"t", "s", "sdot", "xd_x", "xd_y", "xd_z", "dev_t", "dev_n", "dev_b",
                          "delta_n", "delta_b", "f_x", "f_y", "f_z", "f_t", "f_n", "f_b", "engaged",
                          "clutch"},
               rows);
    std::cout << out_file.string() << ": " << rows.size() << " ticks replayed\n";
    return kOk;
  } catch (const std::exception& e) {
    std::cerr << "vfctl fixture replay: " << e.what() << "\n";
    return kFailure;
  }
}

int emg_process(const std::vector<std::string>& args) {
  std::filesystem::path in, cfg, out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--config" && i + 1 < args.size()) cfg = args[++i];
    else if (args[i] == "-o" && i + 1 < args.size()) out = args[++i];
    else if (!args[i].empty() && args[i][0] != '-' && in.empty()) in = args[i];
    else {
      std::cerr << "vfctl emg process: unknown argument '" << args[i] << "'\n";
      return kUsage;
    }
  }
  if (in.empty() || cfg.empty() || out.empty()) {
    std::cerr << "usage: vfctl emg process EMG.csv --config CFG.json -o OUT.csv\n";
    return kUsage;
  }
  try {
    const auto s = emg::process_emg_csv(in, cfg, out);
    std::cout << out.string() << ": " << s.samples << " samples (" << s.input_format << "), "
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
