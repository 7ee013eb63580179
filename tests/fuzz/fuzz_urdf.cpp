// libFuzzer target: loading the robot model from a URDF (common/robot/robot_model.hpp,
// RobotModel::configure(ModelParams)), as robot-driver does at start: urdfdom, the URDF
// -> KDL conversion (urdf_chain.hpp) and the model's structural checks, and the physical
// checks as they land there (issue 15: masses, inertias, limits, frames).
//
// Input: the URDF text, loaded from base_link to tcp. Seeds (corpus/urdf/):
// configs/robot/miro_like.urdf and tests/robot/data/rrp_test.urdf.
//
// Property for a model that loads: at q = 0 and at a pose taken from the input, compute()
// succeeds with finite kinematics and a symmetric positive-definite joint inertia M (the
// controller inverts it; a model that gives anything else should have been refused).
// Expected errors: config::ConfigError, std::runtime_error (robot_model.hpp). urdfdom
// writes its parse errors to stderr: deploy/run-fuzz.sh runs this target with stderr
// closed (-close_fd_mask=2; sanitizer reports still show, a property's message does not:
// run the saved input by hand, `build-fuzz/bin/fuzz_urdf INPUT`, to read it).
#include <Eigen/Cholesky>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include "avf/robot/robot_model.hpp"
#include "fuzz_util.hpp"

namespace {

void check_kinematics(avf::robot::RobotModel& model, const avf::robot::VectorJ& q) {
  avf::robot::Kinematics k;
  const bool ok = model.compute(q, avf::robot::VectorJ::Zero(), k);
  AVF_FUZZ_CHECK(ok, "compute() failed on a model that loaded");
  AVF_FUZZ_CHECK(k.M.allFinite() && k.g.allFinite() && k.c.allFinite() && k.p_tcp.allFinite() &&
                     k.J_tcp.allFinite() && k.tool_axis.allFinite(),
                 "kinematics that are not finite on a model that loaded");
  AVF_FUZZ_CHECK((k.M - k.M.transpose()).norm() <= 1e-9 * (1 + k.M.norm()), "M is not symmetric");
  const Eigen::LLT<avf::robot::MatrixJ> llt(k.M);
  AVF_FUZZ_CHECK(llt.info() == Eigen::Success, "M is not positive definite on a model that loaded");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  avf::robot::ModelParams params;
  params.urdf = avf::fuzz::scratch_file("robot.urdf", std::span(data, size));
  avf::robot::RobotModel model;
  try {
    model.configure(params);
  } catch (const avf::config::ConfigError& e) {
    avf::fuzz::check_message(e.what());
    return 0;
  } catch (const std::runtime_error& e) {
    avf::fuzz::check_message(e.what());
    return 0;
  }
  check_kinematics(model, avf::robot::VectorJ::Zero());
  // A pose from the input's bytes, within the joint limits.
  avf::robot::VectorJ q;
  const auto& joints = model.joints();
  for (int i = 0; i < q.size(); ++i) {
    const auto& jn = joints[static_cast<std::size_t>(i)];
    const double u = size > 0 ? static_cast<double>(data[static_cast<std::size_t>(i) % size]) / 255.0 : 0.5;
    const bool bounded = std::isfinite(jn.upper - jn.lower) && jn.lower <= jn.upper;
    q[i] = bounded ? jn.lower + u * (jn.upper - jn.lower) : (u - 0.5) * 6.0;
  }
  check_kinematics(model, q);
  return 0;
}
