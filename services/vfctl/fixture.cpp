// vfctl fixture and robot: switch the fixture, replay the fixture law offline, and put
// the simulated robot back at its start pose.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <iostream>
#include <mutex>

#include "avf/dds/fixture_msg.hpp"
#include "console.hpp"
#include "offline.hpp"

namespace avf::vfctl {
namespace {

struct SetOptions {
  std::vector<std::string> assignments;  // KEY=VALUE, keys of the fixture section
  double timeout_s = 10;
};

// The set in force, as fixture-controller publishes it (latched), or nullopt.
std::optional<msg::FixtureParameters> in_force(dds::Participant& participant, double timeout_s) {
  std::mutex m;
  std::condition_variable cv;
  std::optional<msg::FixtureParameters> found;
  dds::Reader<msg::FixtureParameters> reader(participant, [&](const msg::FixtureParameters& p, const auto&) {
    if (p.request_id() != 0) return;  // someone's request, not the set in force
    std::lock_guard lock(m);
    found = p;
    cv.notify_all();
  });
  std::unique_lock lock(m);
  cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return found.has_value(); });
  return found;
}

int run_set(Console& console, const SetOptions& o) {
  // Parse every assignment before anything goes over DDS.
  std::vector<std::pair<const fixture::NumberParam*, double>> changes;
  std::optional<fixture::CorridorShape> shape;
  for (const auto& a : o.assignments) {
    const auto eq = a.find('=');
    const std::string key = a.substr(0, eq);
    const std::string text = eq == std::string::npos ? "" : a.substr(eq + 1);
    if (eq == std::string::npos || text.empty()) {
      std::cerr << "vfctl fixture set: '" << key.substr(0, 64) << "' is not KEY=VALUE\n";
      return kExitUsage;
    }
    if (key == "shape") {
      const auto names = fixture::shape_names();
      const auto it = std::find(names.begin(), names.end(), text);
      if (it == names.end()) {
        std::cerr << "vfctl fixture set: shape must be rectangular, elliptical or stadium\n";
        return kExitUsage;
      }
      shape = static_cast<fixture::CorridorShape>(it - names.begin());
      continue;
    }
    const fixture::NumberParam* param = nullptr;
    for (const auto& n : fixture::number_params()) if (key == n.key) param = &n;
    if (param == nullptr || key == "dt_max") {
      std::cerr << "vfctl fixture set: unknown or not live key '" << key.substr(0, 64)
                << "' (the keys of the fixture section, docs/configuration.md; dt_max is not live)\n";
      return kExitUsage;
    }
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) {
      std::cerr << "vfctl fixture set: " << key << " takes a finite number (got '" << text.substr(0, 64) << "')\n";
      return kExitUsage;
    }
    changes.emplace_back(param, v);
  }
  auto current = in_force(console.participant(), std::min(o.timeout_s, 5.0));
  if (!current) {
    std::cerr << "vfctl fixture set: no parameter set in force on domain " << console.domain_id()
              << " (is fixture-controller running?)\n";
    return kExitFailure;
  }
  auto p = dds::params_from_msg(*current, fixture::FixtureParams{});
  for (const auto& [param, v] : changes) p.*(param->member) = v;
  if (shape) p.shape = *shape;
  msg::FixtureParameters request;
  dds::params_to_msg(p, current->revision() + 1, request);
  return send_parameters(console, request, o.timeout_s);
}

}  // namespace

void add_fixture(CLI::App& app, Command& chosen) {
  auto* fixture = app.add_subcommand("fixture", "Switches the fixture on or off; replay (offline)");
  fixture->require_subcommand(1);
  auto add_switch = [&](const char* verb, double enable, const char* what) {
    fixture->add_subcommand(verb, what)->callback([&chosen, enable] {
      chosen = [enable](Console& console) {
        msg::SessionCommand c;
        c.kind(msg::COMMAND_FIXTURE_ENABLE);
        c.target("fixture-controller");
        c.value(enable);
        return send_command(console, c);
      };
    });
  };
  add_switch("on", 1.0, "Switches the fixture on");
  add_switch("off", 0.0, "Switches the fixture off (free-motion trials run with it off)");

  auto set = std::make_shared<SetOptions>();
  auto* set_cmd = fixture->add_subcommand("set", "Changes live parameters of fixture-controller");
  set_cmd->footer(
      "KEY is a key of the fixture section (docs/configuration.md), e.g. k_b=1200 delta_bar_n=0.005.\n"
      "The set in force is read, changed and sent as the next revision; fixture-controller applies it\n"
      "only within the configuration's bounds and robot-driver's force budget, and says why not.");
  set_cmd->add_option("KEY=VALUE", set->assignments, "the changes")->required();
  set_cmd->add_option("--timeout", set->timeout_s, "seconds to wait for the reply (default 10)")->check(kSeconds);
  on_chosen(set_cmd, chosen, set, run_set);
  fixture->add_subcommand("reset", "Puts fixture-controller's configured parameters back in force")
      ->callback([&chosen] {
        chosen = [](Console& console) {
          msg::SessionCommand c;
          c.kind(msg::COMMAND_PARAMETERS_RESET);
          return send_command(console, c);
        };
      });

  auto r = std::make_shared<ReplayOptions>();
  auto* replay = fixture->add_subcommand("replay", "Runs the fixture law on a trajectory, offline");
  replay->footer(
      "TRAJ.csv columns: t,x,y,z,vx,vy,vz,fx,fy,fz,gamma. The clutch is decided from gamma as\n"
      "intent-estimator decides it (emg::ClutchDecision), with the threshold_open,\n"
      "threshold_close and min_dwell_s of its configuration. docs/fixture.md.");
  replay->add_option("--path", r->path_file, "the path (JSON, from vfctl path fit)")->required()->type_name("PATH.json");
  replay->add_option("--params", r->params_file, "fixture parameters: keys of the fixture section, at top level")
      ->type_name("PARAMS.json");
  replay->add_option("--estimator-config", r->estimator_config,
                     "intent-estimator configuration: its clutch decides (default: the installed one, "
                     "else the source tree's)")
      ->type_name("CFG.json");
  replay->add_option("TRAJ.csv", r->traj_file, "the trajectory")->required();
  replay->add_option("-o", r->out_file, "one row per trajectory row")->required()->type_name("OUT.csv");
  on_chosen(replay, chosen, r, [](Console&, const ReplayOptions& o) { return fixture_replay(o); });

  auto* robot = app.add_subcommand("robot", "reset: the simulated robot back at its start pose");
  robot->require_subcommand(1);
  auto* reset = robot->add_subcommand("reset",
                                      "robot-driver puts the robot back at its start pose, at rest");
  reset->footer("Refused unless the driver is idle, or in FAULT with the pedal released (the simulation's way out "
                "of a fault that moved the tool out of the trocar).");
  reset->callback([&chosen] {
    chosen = [](Console& console) {
      msg::SessionCommand c;
      c.kind(msg::COMMAND_SIM_RESET_ROBOT);
      c.target("robot-driver");
      return send_command(console, c);
    };
  });
}

}  // namespace avf::vfctl
