// robot-driver's configuration (the robot_driver.* keys, docs/configuration.md): the
// clock, the inputs' rules, the tick (DriverParams), the simulation backend and the
// real-time set-up, each declared once with its unit, bounds and description.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/core/periodic_loop.hpp"
#include "avf/robot/driver.hpp"
#include "avf/robot/hand_wrench_hold.hpp"
#include "avf/robot/pedal_gate.hpp"
#include "avf/robot/responder_presence.hpp"
#include "avf/robot/sim_plant.hpp"

namespace avf::robot {

struct DriverServiceParams {
  std::string backend = "sim";
  std::string clock = "realtime";          // "realtime" or "lockstep"
  double command_wait_fraction = 0.5;      // realtime: part of the period to wait for the inputs
  double lockstep_timeout_s = 0.1;         // lockstep: wall-clock wait for the inputs [s]
  double lockstep_gone_wait_s = 0.010;     // lockstep: the wait for an input whose peer is gone [s]
  std::int64_t lockstep_timeouts_to_gone = 2;  // lockstep: full waits in a row that make a peer gone
  double wait_for_peers_s = 0.0;           // before tick 0 [s]
  std::int64_t stop_after_ticks = 0;       // 0: never
  std::string enable_source = "pedal";     // "pedal" or "always"
  double pedal_timeout_s = 1.0;
  bool wait_hand_wrench = true;
  std::int64_t hand_wrench_timeout_ticks = 100;
  double max_hand_force = 200.0;
  DriverParams driver;
  SimParams sim;
  bool lock_memory = false;
  std::int64_t fifo_priority = 0;
  std::int64_t cpu = -1;
  bool fault_injection = false;            // sim: COMMAND_SIM_DROP_INPUT accepted (input_drop.hpp)

  // Declares section "robot_driver" on `top`.
  void declare(config::Section& top);

  bool lockstep() const { return clock == "lockstep"; }
  PedalGateParams pedal_gate() const;
  HandWrenchHoldParams hand_wrench() const;
  // The per-tick wait for one input (FixtureCommand, HandWrench): in lockstep
  // lockstep_timeout_s, or lockstep_gone_wait_s once its peer is gone; in real time
  // command_wait_fraction of the period either way.
  ResponderPresenceParams input_presence() const;
  RealtimeOptions realtime() const;

  // What the start needs beyond the keys' own bounds, checked before it starts (run_service
  // calls this for `--check-config` and for the real start alike, service.hpp): the rules
  // Driver::configure and SimPlant::configure apply (the simulation at the driver's period),
  // and the robot model loaded and checked as they load it (urdf_chain.hpp, robot_model.hpp).
  // Each issue on its full key, e.g. robot_driver.model.urdf.
  std::vector<config::Issue> check_resources() const;
};

// robot-driver's input listeners (FixtureCommand, HandWrench): SCHED_FIFO one below the
// control thread's priority (at least 1) when that is set, else normal scheduling; the
// same CPU; no mlockall (the control thread's covers the process).
RealtimeOptions input_listener_realtime(const RealtimeOptions& control);

}  // namespace avf::robot
