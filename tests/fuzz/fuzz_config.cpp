// libFuzzer target: the configuration loader (common/core/config.hpp) as a service's
// start runs it: config::read_json_file, then config::bind_or_throw with the keys every
// service shares (CommonParams: dds, log, heartbeat) and the service's own declared
// sections, which check types, bounds, unknown keys and the cross-field rules.
//
// Input: [service: u8][the configuration file]. The first byte picks (mod 5):
//   0 fixture-controller  fixture::ControllerParams
//   1 robot-driver        robot::DriverServiceParams
//   2 sim-operator        sim::OperatorParams (the subject table: arrays of objects)
//   3 intent-estimator    its "intent" section (emg::EmgPipelineParams)
//   4 vfctl emg process   emg::load_pipeline_params (a service file or the bare section)
// Seeds: configs/*.json, each behind its service's byte (corpus/config/).
//
// Expected outcomes: success, or config::ConfigError with at least one issue, each naming
// its key or saying what is wrong. Any other exception escapes and is a finding.
#include <cstddef>
#include <cstdint>
#include <span>

#include "avf/core/config.hpp"
#include "avf/dds/service.hpp"
#include "avf/emg/offline.hpp"
#include "avf/fixture/controller_params.hpp"
#include "avf/robot/service_params.hpp"
#include "avf/sim/operator_params.hpp"
#include "fuzz_util.hpp"

namespace {

// What a service's run_service binds: CommonParams, then the service's Params.
template <class Params>
void bind_service(const std::filesystem::path& file) {
  const auto json = avf::config::read_json_file(file);
  avf::CommonParams common;
  Params params;
  avf::config::bind_or_throw(json, file.parent_path(), file.string(), [&](avf::config::Section& top) {
    common.declare(top);
    params.declare(top);
  });
}

// intent-estimator's Params (services/intent-estimator/main.cpp): the pipeline under "intent".
struct IntentParams {
  avf::emg::EmgPipelineParams pipeline;
  void declare(avf::config::Section& top) {
    top.section("intent", "intent-estimator", [this](avf::config::Section& s) { pipeline.declare(s); });
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto file = avf::fuzz::scratch_file("service.json", std::span(data + 1, size - 1));
  try {
    switch (data[0] % 5) {
      case 0: bind_service<avf::fixture::ControllerParams>(file); break;
      case 1: bind_service<avf::robot::DriverServiceParams>(file); break;
      case 2: bind_service<avf::sim::OperatorParams>(file); break;
      case 3: bind_service<IntentParams>(file); break;
      default: (void)avf::emg::load_pipeline_params(file); break;
    }
  } catch (const avf::config::ConfigError& e) {
    AVF_FUZZ_CHECK(!e.issues().empty(), "a ConfigError without issues");
    for (const auto& issue : e.issues()) {
      AVF_FUZZ_CHECK(!issue.reason.empty(), "an issue without a reason (key '" + issue.key + "')");
    }
    avf::fuzz::check_message(e.what());
  }
  return 0;
}
