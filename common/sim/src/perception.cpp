#include "avf/sim/perception.hpp"

#include <cmath>

#include <Eigen/Geometry>  // cross()

namespace avf::sim {

namespace {
constexpr double kTraceCorrectionLeak_s = 1.0;  // tracing: leak of the visual correction [s]
constexpr double kForget_s = 0.5;               // neither positioning nor pressing: the correction fades [s]
}  // namespace

void Perception::reset() {
  correction_.setZero();
  guidance_.setZero();
  learnt_.setZero();
}

void Perception::update(const PerceptionInput& in) {
  const path::TaskDefinition& task = *in.task;
  const Eigen::Vector3d& x = in.tip;
  const double dt = in.dt;
  // The guiding force felt: its part across the line in the plane of the paper, at the
  // tool's nearest point (warm-started from the last tick's).
  s_felt_ = task.path.project_local(task.plane.project(x), s_felt_, 0.01);
  path::Frame felt_frame;
  task.path.evaluate(s_felt_, felt_frame);
  const Eigen::Vector3d across = task.plane.normal.cross(felt_frame.e_t).normalized();
  const Eigen::Vector3d felt =
      in.fixture_force.allFinite() ? Eigen::Vector3d(in.fixture_force.dot(across) * across) : Eigen::Vector3d::Zero();
  const double gtau = p_.guidance_filter_s;
  guidance_ += (felt - guidance_) * (gtau > 0 ? 1.0 - std::exp(-dt / gtau) : 1.0);
  const double gn = guidance_.norm();
  const bool guided = gn > p_.guidance_felt;
  // A visual correction step `dc` loses its part against the felt guidance.
  auto along_guidance = [&](Eigen::Vector3d dc) {
    if (guided) {
      const Eigen::Vector3d g = guidance_ / gn;
      const double against = dc.dot(g);
      if (against < 0) dc -= against * g;
    }
    return dc;
  };
  // Pushed back by the corridor, the person learns where the line is: the part of their
  // misjudgement across the line fades while they feel it, and what they learnt stays
  // with them, fading over guidance_memory_s.
  {
    const Eigen::Vector2d a(across.dot(task.plane.u), across.dot(task.plane.v));
    if (guided) {
      const double k = 1.0 - std::exp(-dt / p_.guidance_recentre_s);
      learnt_ -= k * a.dot(misjudgement(in.drift, in.aim)) * a;
    } else {
      learnt_ *= std::exp(-dt / p_.guidance_memory_s);
    }
  }
  const Eigen::Vector2d bias = misjudgement(in.drift, in.aim);
  // Touching down (on a target or the start of the curve), until pressed.
  const bool positioning = in.phase == Phase::kTouchDown && !in.placed;
  const Eigen::Vector3d& u = task.plane.u;
  const Eigen::Vector3d& w = task.plane.v;
  if (positioning && dt > 0) {
    // 3-D: seen from above and from the side (the tool may need a firmer push along its
    // axis to lengthen through the trocar).
    const Eigen::Vector3d aim_point = in.reference + bias.x() * u + bias.y() * w;
    Eigen::Vector3d e = aim_point - x;
    const double en = e.norm();
    if (en > p_.visual_dead_band) {
      e *= (en - p_.visual_dead_band) / en;
      correction_ += along_guidance(e * (dt / p_.visual_time_constant_s));
    }
    const double cn = correction_.norm();
    if (cn > p_.visual_max_correction) correction_ *= p_.visual_max_correction / cn;
  } else if (in.phase == Phase::kTrace && dt > 0) {
    // Tracing: the person sees the tip beside the line (where they believe it is: the
    // drift is what they do not see) and corrects across it, beyond the dead band, with
    // a leak so that the correction stays a nudge (the fixture can still hold the tip
    // closer than the hand would).
    path::Frame f;
    task.path.evaluate(in.s_ref, f);
    const Eigen::Vector3d lateral = task.plane.normal.cross(f.e_t).normalized();
    const Eigen::Vector2d line = in.drift + learnt_;
    const double e = (in.reference + line.x() * u + line.y() * w - x).dot(lateral);
    const double beyond = std::abs(e) - p_.visual_dead_band;
    if (beyond > 0)
      correction_ += along_guidance(std::copysign(beyond, e) * lateral * (dt / p_.visual_time_constant_s));
    correction_ *= std::exp(-dt / kTraceCorrectionLeak_s);
    const double cn = correction_.norm();
    if (cn > p_.visual_max_correction) correction_ *= p_.visual_max_correction / cn;
  } else if (in.phase != Phase::kMark && in.phase != Phase::kTouchDown) {  // pressing: keep it
    correction_ *= std::exp(-dt / kForget_s);
  }
}

}  // namespace avf::sim
