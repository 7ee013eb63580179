#include "avf/robot/service_params.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace avf::robot {

void DriverServiceParams::declare(config::Section& top) {
  top.section("robot_driver", "robot-driver", [this](config::Section& s) {
    s.string("backend", backend, "the robot behind the driver (a lab adds its own: docs/robot.md)", {"sim"});
    s.string("clock", clock,
             "realtime: ticks on absolute deadlines; lockstep: the next tick starts as soon as this "
             "tick's command arrived (simulation only)",
             {"realtime", "lockstep"});
    s.number("command_wait_fraction", command_wait_fraction, {.min = 0.0, .max = 0.95}, "",
             "realtime: part of the period to wait for the fixture command of the current tick");
    s.number("lockstep_timeout_s", lockstep_timeout_s, {.min = 1e-4, .max = 10.0}, "s",
             "lockstep: wall-clock wait for this tick's command before the tick counts it missed");
    s.number("lockstep_gone_wait_s", lockstep_gone_wait_s, {.min = 1e-4, .max = 0.1}, "s",
             "lockstep: the wait instead, for an input whose publisher is known to be gone (no writer "
             "matched, or lockstep_timeouts_to_gone full waits in a row heard nothing from it): a dead "
             "fixture-controller then costs that many full waits and this per further tick until the "
             "watchdog's SAFE (missed_ticks_to_safe ticks); the full wait again once a writer matches or "
             "any sample of the input arrives (docs/robot.md, Clocks)");
    s.integer("lockstep_timeouts_to_gone", lockstep_timeouts_to_gone, {.min = 1, .max = 1000}, "ticks",
              "lockstep: this many ticks in a row that waited lockstep_timeout_s and heard nothing at "
              "all from an input's publisher make it gone");
    s.number("wait_for_peers_s", wait_for_peers_s, {.min = 0.0, .max = 600.0}, "s",
             "before the first tick, wait up to this long for a fixture-command publisher and a "
             "robot-state subscriber and handshake tick 0 with them (scripted and lockstep runs start "
             "with their peers; the backend is not stepped meanwhile, so keep 0 on a real robot)");
    s.integer("stop_after_ticks", stop_after_ticks, {.min = 0}, "ticks",
              "stop (exit 0) after this many ticks, logging the final counters (scripted runs; 0: never)");
    s.string("enable_source", enable_source,
             "pedal: fixture force only while the Pedal topic says pressed; always: enable held "
             "(simulation and tests without a pedal)",
             {"pedal", "always"});
    s.number("pedal_timeout_s", pedal_timeout_s, {.min = 0.01, .max = 60.0}, "s",
             "a pedal that has not published for this long counts as released (wall clock)");
    s.section("hand_wrench", "simulation: the simulated operator's hand on the tool", [this](config::Section& h) {
      h.boolean("wait", wait_hand_wrench,
                "while a hand-wrench publisher is matched, wait for the HandWrench of the "
                "current tick as for the command");
      h.integer("timeout_ticks", hand_wrench_timeout_ticks, {.min = 1, .max = 100000}, "ticks",
                "a hand wrench older than this many ticks is dropped (zero wrench)");
      h.number("max_force", max_hand_force, {.min = 0.0, .max = 2000.0, .min_exclusive = true}, "N",
               "a hand wrench with a larger or non-finite force is rejected");
    });
    driver.declare(s);
    s.section("sim", "simulation backend", [this](config::Section& m) {
      sim.declare(m, false);
      m.boolean("fault_injection", fault_injection,
                "accept COMMAND_SIM_DROP_INPUT: the samples of one input (fixture_command, hand_wrench, "
                "pedal) discarded for a window as if lost in transit, for the fault matrix "
                "(docs/reliability.md); off: the command is refused. Only with the sim backend");
    });
    s.section("realtime", "real-time set-up", [this](config::Section& r) {
      r.boolean("lock_memory", lock_memory, "mlockall at start");
      r.integer("fifo_priority", fifo_priority, {.min = 0, .max = 99}, "",
                "SCHED_FIFO priority of the control thread (0: normal scheduling)");
      r.integer("cpu", cpu, {.min = -1, .max = 1023}, "", "pin the control thread to a CPU (-1: no)");
    });
    s.require(clock != "lockstep" || backend == "sim", "clock", "lockstep needs the sim backend");
    s.require(!fault_injection || backend == "sim", "sim.fault_injection",
              "fault injection drops real inputs of a real robot: it is only for the sim backend (backend is \"" +
                  backend + "\"); set it false");
    s.require(lockstep_gone_wait_s <= lockstep_timeout_s, "lockstep_gone_wait_s",
              (std::ostringstream() << lockstep_gone_wait_s << " s must not exceed lockstep_timeout_s ("
                                    << lockstep_timeout_s << " s)").str());
  });
}

PedalGateParams DriverServiceParams::pedal_gate() const {
  return {.use_pedal = enable_source == "pedal",
          .lockstep = lockstep(),
          .timeout_ns = static_cast<std::int64_t>(pedal_timeout_s * 1e9)};
}

HandWrenchHoldParams DriverServiceParams::hand_wrench() const {
  return {.timeout_ticks = static_cast<std::uint64_t>(hand_wrench_timeout_ticks), .max_force = max_hand_force};
}

ResponderPresenceParams DriverServiceParams::input_presence() const {
  if (!lockstep()) {
    // Real time: a fraction of the 1 ms period is short already; a gone peer changes nothing.
    const auto period_ns = static_cast<std::int64_t>(std::llround(driver.period_s * 1e9));
    const auto wait_ns = static_cast<std::int64_t>(command_wait_fraction * static_cast<double>(period_ns));
    return {.full_wait_ns = wait_ns, .gone_wait_ns = wait_ns, .timeouts_to_gone = lockstep_timeouts_to_gone};
  }
  return {.full_wait_ns = static_cast<std::int64_t>(lockstep_timeout_s * 1e9),
          .gone_wait_ns = static_cast<std::int64_t>(lockstep_gone_wait_s * 1e9),
          .timeouts_to_gone = lockstep_timeouts_to_gone};
}

std::vector<config::Issue> DriverServiceParams::check_resources() const {
  std::vector<config::Issue> issues;
  const auto add = [&issues](const std::string& prefix, std::vector<config::Issue> found) {
    for (config::Issue& i : found) issues.push_back({prefix + i.key, std::move(i.reason)});
  };
  add("robot_driver.", driver.validate());  // Driver::configure's rules (model.* included)
  if (backend == "sim") {
    SimParams as_run = sim;
    as_run.period_s = driver.period_s;  // robot-driver steps the simulation at its own period
    add("robot_driver.sim.", as_run.validate());
  }
  // The model as Driver::configure and SimPlant::configure load it: the URDF read, its
  // physical checks and the 8-DoF structure (once its keys are valid at all).
  if (driver.model.validate().empty()) {
    try {
      RobotModel model;
      model.configure(driver.model);
    } catch (const config::ConfigError& e) {
      add("robot_driver.model.", e.issues());
    }
  }
  return issues;
}

RealtimeOptions DriverServiceParams::realtime() const {
  return {.lock_memory = lock_memory, .fifo_priority = static_cast<int>(fifo_priority), .cpu = static_cast<int>(cpu)};
}

RealtimeOptions input_listener_realtime(const RealtimeOptions& control) {
  RealtimeOptions o = control;
  o.lock_memory = false;
  o.fifo_priority = control.fifo_priority > 0 ? std::max(1, control.fifo_priority - 1) : 0;
  return o;
}

}  // namespace avf::robot
