// The seam between robot-driver and a robot: what a lab implements for its hardware
// (docs/robot.md, "Backend interface"). The simulation (SimBackend in sim_plant.hpp) is
// the reference implementation.
//
// Per tick the driver calls read() once, computes, then write() once. Both run on the
// 1 kHz thread: they must not allocate or block longer than the robot's own protocol
// requires, and never throw.
//   read():  the newest measured joint state; false if none is available this tick
//            (communication lost; the driver counts it and goes to its safe behaviour).
//   write(): the joint torques to apply until the next write [N*m; N for the linear
//            axis], gravity compensation included (the driver computes g(q)); false if
//            the robot did not accept them (it then applies its own safe behaviour).
#pragma once

#include <cstdint>

#include "avf/robot/types.hpp"

namespace avf::robot {

struct BackendState {
  std::int64_t stamp_ns = 0;        // the backend's clock (simulation: simulated time)
  VectorJ q = VectorJ::Zero();      // [rad; m]
  VectorJ qd = VectorJ::Zero();     // [rad/s; m/s]
  VectorJ tau_measured = VectorJ::Zero();  // link-side joint torque sensors [N*m; N]
  // A surface sensor, if the setup has one (the simulation does): the tip touches the
  // drawing surface, and the surface's normal force on it [N]. Others leave false / 0.
  bool in_contact = false;
  double contact_force = 0;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual const char* name() const = 0;
  virtual bool read(BackendState& state) = 0;
  virtual bool write(const VectorJ& tau) = 0;
};

}  // namespace avf::robot
