#include "avf/robot/pedal_gate.hpp"

namespace avf::robot {

void PedalGate::configure(const PedalGateParams& params) {
  p_ = params;
  reset();
}

void PedalGate::reset() {
  pressed_ = false;
  alive_ns_ = 0;
}

bool PedalGate::update(const PedalSample* newest, std::int64_t tick_stamp_ns, std::int64_t now_ns) {
  if (!p_.use_pedal) return true;
  if (newest != nullptr) {
    alive_ns_ = newest->received_ns;
    // Same stamp as this tick's state: written in answer to it; counts from the next tick.
    if (!(p_.lockstep && newest->stamp_ns == tick_stamp_ns)) pressed_ = newest->pressed;
  }
  return pressed_ && alive_ns_ != 0 && now_ns - alive_ns_ <= p_.timeout_ns;
}

}  // namespace avf::robot
