// robot-driver's configuration (the robot_driver.* keys, docs/configuration.md): the
// clock, the inputs' rules, the tick (DriverParams), the simulation backend and the
// real-time set-up, each declared once with its unit, bounds and description.
#pragma once

#include <cstdint>
#include <string>

#include "avf/core/config.hpp"
#include "avf/core/periodic_loop.hpp"
#include "avf/robot/driver.hpp"
#include "avf/robot/hand_wrench_hold.hpp"
#include "avf/robot/pedal_gate.hpp"
#include "avf/robot/sim_plant.hpp"

namespace avf::robot {

struct DriverServiceParams {
  std::string backend = "sim";
  std::string clock = "realtime";          // "realtime" or "lockstep"
  double command_wait_fraction = 0.5;      // realtime: part of the period to wait for the inputs
  double lockstep_timeout_s = 0.1;         // lockstep: wall-clock wait for the inputs [s]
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

  // Declares section "robot_driver" on `top`.
  void declare(config::Section& top);

  bool lockstep() const { return clock == "lockstep"; }
  PedalGateParams pedal_gate() const;
  HandWrenchHoldParams hand_wrench() const;
  RealtimeOptions realtime() const;
};

}  // namespace avf::robot
