// Simulation plant: forward dynamics of the URDF model (KDL ChainDynParam for M, C q_dot,
// g), integrated with RK4 (default) or semi-implicit Euler, with sub-steps within each
// control period. Joint viscous damping and regularised Coulomb friction (from the URDF
// <dynamics>), spring-damper end stops at the position limits, a drawing plane with
// penalty contact and regularised Coulomb friction, an optional tip anchor (a stiff
// spring holding the tip at a point: a "fixed contact" for static force checks), and the
// operator's hand wrench at the tip. All contact and spring forces are evaluated inside
// every integration stage.
//
//   M qdd + C qd + g = tau_motor + tau_friction + tau_stops + J_tcp^T [f_tip; m_tip]
//   f_tip = f_hand + f_plane + f_anchor
//   tau_measured = tau_motor + tau_friction + noise (link-side torque sensors)
//
// Real-time: step() allocates nothing.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/robot/backend.hpp"
#include "avf/robot/robot_model.hpp"
#include "avf/robot/types.hpp"

namespace avf::robot {

struct DrawingPlaneParams {
  bool enabled = true;
  double point[3] = {0.50, 0.0, 0.05};  // a point of the plane, base frame [m] (under the start tip)
  double normal[3] = {0.0, 0.0, 1.0};   // outward normal (the side the tool comes from)
  double stiffness = 5000.0;    // [N/m]
  double damping = 20.0;        // [N*s/m], only while pressing
  double friction = 0.3;        // Coulomb coefficient mu
  double slip_velocity = 0.002; // regularisation of the friction law [m/s]

  void declare(config::Section& s);
};

struct SimParams {
  double period_s = 0.001;      // control period: one step() [s]
  int substeps = 2;             // integration steps per period
  std::string integrator = "rk4";  // "rk4" or "semi_implicit"
  double friction_velocity = 0.02;  // regularisation of joint Coulomb friction [rad/s]
  double friction_scale = 1.0;  // scales the URDF Coulomb friction (0: off)
  double torque_noise = 0.02;   // std of the measured-torque noise [N*m, N]
  std::int64_t seed = 1;
  double stop_stiffness = 500.0;  // end stops beyond the URDF limits [N*m/rad]
  double stop_damping = 10.0;
  double initial_q[kDof] = {0.0, 0.3317, 0.0, 1.288, 0.0, 1.5219, 0.0, 0.05};  // tool vertical, tip 1 cm above the plane
  DrawingPlaneParams plane;

  // with_period = false: the owner sets period_s (robot-driver: its own control period).
  void declare(config::Section& s, bool with_period = true);
  std::vector<config::Issue> validate() const;
};

struct SimState {
  double t = 0;                          // simulated time [s]
  VectorJ q = VectorJ::Zero(), qd = VectorJ::Zero();
  VectorJ tau_motor = VectorJ::Zero();   // commanded, held over the period
  VectorJ tau_measured = VectorJ::Zero();
  Eigen::Vector3d p_tcp = Eigen::Vector3d::Zero(), v_tcp = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_contact_base = Eigen::Vector3d::Zero();  // plane + anchor on the tip [N]
  Eigen::Vector3d f_plane_base = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_anchor_base = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_hand_base = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_hand_base = Eigen::Vector3d::Zero();
  bool in_contact = false;               // tip pressing on the drawing plane
  double penetration = 0;                // [m], > 0 in contact
};

class SimPlant {
 public:
  // Loads its own copy of the model. Throws config::ConfigError / std::runtime_error.
  void configure(const ModelParams& model, const SimParams& params);
  void configure(RobotModel model, const SimParams& params);
  const SimParams& params() const { return p_; }
  RobotModel& model() { return model_; }

  // Joint state to start from (velocity zero if omitted).
  void reset(const VectorJ& q, const VectorJ& qd = VectorJ::Zero());
  void reset() { reset(VectorJ(p_.initial_q)); }
  // Back at initial_q, at rest, in the middle of a run: the clock goes on (stamps stay
  // monotonic) and the torque noise starts again from its seed, so what follows is the
  // same whenever it is called (the simulated lab starts each trial from here).
  void reposition();

  // Inputs held until changed: the hand wrench at the tip (base frame, on the tool).
  void set_hand_wrench(const Eigen::Vector3d& force, const Eigen::Vector3d& moment = Eigen::Vector3d::Zero());
  // A spring-damper holding the tip at `point` (enabled = false releases it).
  void set_tip_anchor(bool enabled, const Eigen::Vector3d& point = Eigen::Vector3d::Zero(),
                      double stiffness = 2e4, double damping = 200.0);
  void set_plane_enabled(bool enabled) { p_.plane.enabled = enabled; }

  // Advances by dt (default the period) with tau_motor held. Returns false (state kept)
  // if tau_motor is not finite or the integration produced a non-finite state.
  bool step(const VectorJ& tau_motor, double dt);
  bool step(const VectorJ& tau_motor) { return step(tau_motor, p_.period_s); }

  const SimState& state() const { return s_; }
  const Eigen::Vector3d& plane_normal() const { return plane_normal_; }  // unit

 private:
  struct Tip {
    Eigen::Vector3d f_plane, f_anchor;
    bool in_contact;
    double penetration;
  };
  // qdd at (q, qd); writes the tip forces.
  void acceleration(const VectorJ& q, const VectorJ& qd, VectorJ& qdd, Tip& tip);
  void contact(const Eigen::Vector3d& p_tcp, const Eigen::Vector3d& v_tcp, Tip& tip) const;
  VectorJ friction(const VectorJ& qd) const;

  RobotModel model_;
  SimParams p_;
  Kinematics k_;
  Eigen::LLT<MatrixJ> llt_;
  VectorJ damping_ = VectorJ::Zero(), coulomb_ = VectorJ::Zero();
  VectorJ lower_ = VectorJ::Zero(), upper_ = VectorJ::Zero();
  Eigen::Vector3d plane_point_ = Eigen::Vector3d::Zero(), plane_normal_ = Eigen::Vector3d::UnitZ();
  bool anchor_on_ = false;
  Eigen::Vector3d anchor_point_ = Eigen::Vector3d::Zero();
  double anchor_k_ = 0, anchor_d_ = 0;
  VectorJ tau_motor_ = VectorJ::Zero();
  SimState s_;
  std::mt19937_64 rng_{1};
  std::normal_distribution<double> noise_{0.0, 1.0};
};

// The simulation as a Backend: write() holds the torque for one period and advances the
// plant; read() returns the state at the current simulated time.
class SimBackend final : public Backend {
 public:
  explicit SimBackend(SimPlant& plant) : plant_(plant) {}
  const char* name() const override { return "sim"; }
  bool read(BackendState& state) override;
  bool write(const VectorJ& tau) override { return plant_.step(tau); }
  SimPlant& plant() { return plant_; }

 private:
  SimPlant& plant_;
};

}  // namespace avf::robot
