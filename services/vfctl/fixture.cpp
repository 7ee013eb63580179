// vfctl fixture and robot: switch the fixture, replay the fixture law offline, and put
// the simulated robot back at its start pose.
#include "console.hpp"
#include "offline.hpp"

namespace avf::vfctl {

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
        return send_command(console.participant(), c);
      };
    });
  };
  add_switch("on", 1.0, "Switches the fixture on");
  add_switch("off", 0.0, "Switches the fixture off (free-motion trials run with it off)");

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
  reset->footer("Refused unless the driver is idle (pedal released).");
  reset->callback([&chosen] {
    chosen = [](Console& console) {
      msg::SessionCommand c;
      c.kind(msg::COMMAND_SIM_RESET_ROBOT);
      c.target("robot-driver");
      return send_command(console.participant(), c);
    };
  });
}

}  // namespace avf::vfctl
