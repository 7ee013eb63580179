// vfctl emg: intent-estimator's calibration over DDS, and the EMG chain run offline.
#include <iostream>

#include "console.hpp"
#include "offline.hpp"

namespace avf::vfctl {
namespace {

struct CalibrateOptions {
  std::string phase;  // rest | mvc
  double seconds = 5.0;
  std::string subject;
};

int run_calibrate(Console& console, const CalibrateOptions& o) {
  msg::SessionCommand c;
  c.kind(o.phase == "rest" ? msg::COMMAND_EMG_CALIBRATE_REST : msg::COMMAND_EMG_CALIBRATE_MVC);
  c.target("intent-estimator");
  c.value(o.seconds);
  c.subject(o.subject);
  std::cout << "recording " << o.phase << " for " << o.seconds
            << " s: intent-estimator prompts the subject (avf/calibration) and opens the window after its lead-in "
               "(intent.calibration.settle_s)...\n";
  // The reply comes once the window closed: its length, the lead-in (at most 10 s) and a margin.
  return send_command(console, c, o.seconds + 10.0 + 15.0);
}

// A calibration recording lasts (0, 120] s: longer tires the subject (MVC) for nothing.
const CLI::Validator kRecordingSeconds(
    [](std::string& text) -> std::string {
      const auto v = parse_seconds(text);
      return v && *v > 0 && *v <= 120 ? "" : "must be in (0, 120] seconds (got '" + text + "')";
    },
    "SECONDS");

}  // namespace

void add_emg(CLI::App& app, Command& chosen) {
  auto* emg = app.add_subcommand("emg", "intent-estimator's calibration; process a recording (offline)");
  emg->require_subcommand(1);

  auto cal = std::make_shared<CalibrateOptions>();
  auto* calibrate = emg->add_subcommand(
      "calibrate", "Records the rest level or the maximum voluntary contraction");
  calibrate->add_option("PHASE", cal->phase, "rest or mvc")->required()->check(one_of({"rest", "mvc"}));
  calibrate->add_option("--seconds", cal->seconds, "length of the recording")
      ->check(kRecordingSeconds)
      ->capture_default_str();
  calibrate->add_option("--subject", cal->subject, "subject id stored with the calibration");
  on_chosen(calibrate, chosen, cal, run_calibrate);

  auto proc = std::make_shared<EmgProcessOptions>();
  auto* process = emg->add_subcommand(
      "process", "Runs the EMG chain on a recording (MAV, gamma, clutch), offline");
  process->add_option("EMG.csv", proc->in, "the recording (avf or libemg CSV)")->required();
  process->add_option("--config", proc->config, "intent-estimator configuration or its intent section")
      ->required()
      ->type_name("CFG.json");
  process->add_option("-o", proc->out, "one row per sample")->required()->type_name("OUT.csv");
  on_chosen(process, chosen, proc, [](Console&, const EmgProcessOptions& o) { return emg_process(o); });
}

}  // namespace avf::vfctl
