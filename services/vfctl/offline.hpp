// vfctl's offline modes: the same code as the services, run on files (no DDS).
#pragma once

#include <string>
#include <vector>

namespace avf::vfctl {

// vfctl path fit DEMO.csv -o PATH.json [--name NAME] [--closed] [--resample-step M]
//                [--smoothing M] [--table-step M]
int path_fit(const std::vector<std::string>& args);

// vfctl fixture replay --path PATH.json [--params PARAMS.json] TRAJ.csv -o OUT.csv
int fixture_replay(const std::vector<std::string>& args);

// vfctl emg process EMG.csv --config CFG.json -o OUT.csv
int emg_process(const std::vector<std::string>& args);

}  // namespace avf::vfctl
