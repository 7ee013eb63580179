#include "avf/robot/hand_wrench_hold.hpp"

namespace avf::robot {

void HandWrenchHold::configure(const HandWrenchHoldParams& params) {
  p_ = params;
  reset();
}

void HandWrenchHold::reset() {
  applied_seq_ = 0;
  applied_ = false;
}

bool HandWrenchHold::accept(const HandWrenchSample& w) const {
  const Eigen::Vector3d f(w.force), m(w.torque);
  return f.allFinite() && m.allFinite() && f.norm() <= p_.max_force;
}

HandWrenchHold::Action HandWrenchHold::update(bool have_this_ticks, std::uint64_t tick) {
  if (have_this_ticks) {
    applied_seq_ = tick;
    applied_ = true;
    return Action::kApply;
  }
  if (applied_ && tick - applied_seq_ > p_.timeout_ticks) {
    applied_ = false;
    return Action::kRelease;
  }
  return Action::kHold;
}

}  // namespace avf::robot
