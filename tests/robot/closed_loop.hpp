// Test helper: the robot-driver tick without DDS: plant -> model -> observer -> safety ->
// controller -> safety -> plant, as robot-driver wires the avf_robot classes.
#pragma once

#include <algorithm>

#include "avf/robot/force_estimator.hpp"
#include "avf/robot/hierarchical_controller.hpp"
#include "avf/robot/robot_model.hpp"
#include "avf/robot/safety_stage.hpp"
#include "avf/robot/sim_plant.hpp"

namespace avf::robot::testing {

inline ModelParams miro_params() {
  ModelParams p;
  p.urdf = AVF_ROBOT_URDF;
  return p;
}

struct ClosedLoop {
  RobotModel model;
  SimPlant plant;
  HierarchicalController controller;
  ForceEstimator estimator;
  SafetyStage safety;
  Kinematics k;
  ControllerOutput out;
  ForceEstimate estimate;
  VectorJ tau = VectorJ::Zero();
  Eigen::Vector3d f_ve_command = Eigen::Vector3d::Zero();
  bool enable = true;
  std::uint32_t flags = 0;
  double dt = 0.001;

  explicit ClosedLoop(SimParams sim = {}, ControllerParams ctrl = {}, ForceEstimatorParams obs = {},
                      SafetyParams safe = {}) {
    model.configure(miro_params());
    plant.configure(miro_params(), sim);
    controller.configure(ctrl);
    estimator.configure(obs);
    safety.configure(safe, model.joints());
    dt = sim.period_s;
    restart();
  }

  void restart() {
    model.compute(plant.state().q, plant.state().qd, k);
    controller.reset(k);
    estimator.reset(k);
    safety.reset();
  }

  void tick() {
    const SimState& s = plant.state();
    model.compute(s.q, s.qd, k);
    estimator.update(k, s.tau_measured, dt, estimate);
    flags = 0;
    const Eigen::Vector3d f_ve = safety.limit_force(f_ve_command, enable, dt, flags);
    controller.update(k, ControllerInput{f_ve}, out);
    safety.limit_torque(out.tau, out.tau_g, s.q, s.qd, dt, tau, flags);
    plant.step(tau);
  }

  void run(double seconds) {
    const int n = static_cast<int>(seconds / dt + 0.5);
    for (int i = 0; i < n; ++i) tick();
  }
};

}  // namespace avf::robot::testing
