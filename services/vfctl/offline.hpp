// vfctl's offline modes: the same code as the services, run on files (no DDS). The
// command line is parsed by the groups (path.cpp, fixture.cpp, emg.cpp); these run it.
// Each returns kExitOk, or kExitFailure with the reason on stderr.
#pragma once

#include <filesystem>
#include <string>

#include "avf/path/path.hpp"

namespace avf::vfctl {

// vfctl path fit DEMO.csv -o PATH.json [--name NAME] [--closed] [--resample-step M]
//                [--smoothing M] [--table-step M]
struct PathFitOptions {
  std::filesystem::path demo_file, out_file;
  std::string name;  // empty: the demonstration file's stem
  path::FitOptions fit;
};
int path_fit(const PathFitOptions& o);

// vfctl fixture replay --path PATH.json [--params PARAMS.json]
//                      [--estimator-config CFG.json] TRAJ.csv -o OUT.csv
// The clutch is decided from the gamma column by emg::ClutchDecision with the
// intent-estimator's parameters (threshold_open, threshold_close, min_dwell_s), as live.
struct ReplayOptions {
  std::filesystem::path path_file, params_file, traj_file, out_file;
  std::filesystem::path estimator_config;  // empty: default_estimator_config()
};
int fixture_replay(const ReplayOptions& o);

// The intent-estimator configuration the replay reads without --estimator-config: the
// installed one, else the source tree's (as the QoS profiles are found). Empty if none.
std::filesystem::path default_estimator_config();

// vfctl emg process EMG.csv --config CFG.json -o OUT.csv
struct EmgProcessOptions {
  std::filesystem::path in, config, out;
};
int emg_process(const EmgProcessOptions& o);

}  // namespace avf::vfctl
