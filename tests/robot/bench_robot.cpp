// Per-tick cost of the 8-DoF robot path (docs/robot.md lists the figures):
//   ControllerCycle: model (FK, 2 Jacobians, M, C qd, g) + observer + safety + controller
//   ModelOnly / ControllerOnly: its parts
//   SimStep: one 1 ms simulation step (RK4, 2 sub-steps, contact), and semi-implicit Euler.
#include <benchmark/benchmark.h>

#include "avf/robot/force_estimator.hpp"
#include "avf/robot/hierarchical_controller.hpp"
#include "avf/robot/robot_model.hpp"
#include "avf/robot/safety_stage.hpp"
#include "avf/robot/sim_plant.hpp"

namespace {

using namespace avf::robot;

ModelParams params() {
  ModelParams p;
  p.urdf = AVF_ROBOT_URDF;
  return p;
}

VectorJ q_test() {
  VectorJ q(SimParams{}.initial_q);
  q(2) = 0.2;
  q(4) = -0.1;
  return q;
}

void BM_ModelOnly(benchmark::State& state) {
  RobotModel m;
  m.configure(params());
  Kinematics k;
  const VectorJ q = q_test(), qd = VectorJ::Constant(0.1);
  for (auto _ : state) {
    m.compute(q, qd, k);
    benchmark::DoNotOptimize(k.M.data());
  }
}
BENCHMARK(BM_ModelOnly)->Unit(benchmark::kMicrosecond);

void BM_ControllerOnly(benchmark::State& state) {
  RobotModel m;
  m.configure(params());
  HierarchicalController c;
  c.configure(ControllerParams{});
  Kinematics k;
  m.compute(q_test(), VectorJ::Constant(0.1), k);
  c.reset(k);
  ControllerOutput out;
  const ControllerInput in{Eigen::Vector3d(1, 2, -3)};
  for (auto _ : state) {
    c.update(k, in, out);
    benchmark::DoNotOptimize(out.tau.data());
  }
}
BENCHMARK(BM_ControllerOnly)->Unit(benchmark::kMicrosecond);

void BM_ControllerCycle(benchmark::State& state) {
  RobotModel m;
  m.configure(params());
  HierarchicalController c;
  c.configure(ControllerParams{});
  ForceEstimator e;
  e.configure(ForceEstimatorParams{});
  SafetyStage s;
  s.configure(SafetyParams{}, m.joints());
  Kinematics k;
  VectorJ q = q_test();
  const VectorJ qd = VectorJ::Constant(0.1);
  m.compute(q, qd, k);
  c.reset(k);
  e.reset(k);
  ControllerOutput out;
  ForceEstimate est;
  VectorJ tau;
  std::uint32_t flags = 0;
  for (auto _ : state) {
    q(0) += 1e-7;  // a new state each tick
    m.compute(q, qd, k);
    e.update(k, k.g, 0.001, est);
    const Eigen::Vector3d f = s.limit_force(Eigen::Vector3d(1, 2, -3), true, 0.001, flags);
    c.update(k, ControllerInput{f}, out);
    s.limit_torque(out.tau, out.tau_g, q, qd, 0.001, tau, flags);
    benchmark::DoNotOptimize(tau.data());
  }
}
BENCHMARK(BM_ControllerCycle)->Unit(benchmark::kMicrosecond);

void sim_step(benchmark::State& state, const char* integrator, int substeps) {
  SimParams p;
  p.integrator = integrator;
  p.substeps = substeps;
  SimPlant sim;
  sim.configure(params(), p);
  RobotModel m;
  m.configure(params());
  Kinematics k;
  m.compute(sim.state().q, sim.state().qd, k);
  const VectorJ tau = k.g;  // held: the arm stays (nearly) put, as in a loaded tick
  for (auto _ : state) {
    sim.step(tau);
    benchmark::DoNotOptimize(sim.state().q.data());
  }
}
void BM_SimStepRk4(benchmark::State& state) { sim_step(state, "rk4", 2); }
void BM_SimStepSemiImplicit(benchmark::State& state) { sim_step(state, "semi_implicit", 2); }
BENCHMARK(BM_SimStepRk4)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SimStepSemiImplicit)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
