// The simulated operator's hand on the tool (robot-driver, simulation backend): what the
// plant gets of the HandWrench topic each tick.
//
//   accept()   the listener's check: a wrench with a non-finite value or a force above
//              max_force is rejected (counted by the caller, never applied)
//   update()   the control thread, once per tick after the wait: this tick's wrench is
//              applied; without one the last applied wrench is held (a late wrench, one
//              carrying an earlier tick, is never applied, as for commands) until it is
//              more than timeout_ticks old, then the hand lets go (zero wrench)
//
// Nothing allocates or throws.
#pragma once

#include <Eigen/Core>

#include <cstdint>

namespace avf::robot {

// A HandWrench as the listener hands it over (trivially copyable, for a Mailbox).
struct HandWrenchSample {
  std::uint64_t seq = 0;   // the tick it answers
  double force[3] = {};    // at the tip, base frame [N]
  double torque[3] = {};   // [N*m]
};

struct HandWrenchHoldParams {
  std::uint64_t timeout_ticks = 100;  // hold a missing wrench this long, >= 1
  double max_force = 200.0;           // |force| above: rejected [N], > 0
};

class HandWrenchHold {
 public:
  enum class Action {
    kApply,    // apply this tick's wrench
    kHold,     // leave the plant's wrench as it is
    kRelease,  // the held wrench is too old: zero wrench
  };

  void configure(const HandWrenchHoldParams& params);
  void reset();

  // Listener side (any thread; reads the parameters only).
  bool accept(const HandWrenchSample& w) const;

  // Control thread, once per tick: `have_this_ticks` says a wrench carrying `tick`
  // arrived in time.
  Action update(bool have_this_ticks, std::uint64_t tick);

  bool holding() const { return applied_; }  // a received wrench is applied (this tick's or held)

 private:
  HandWrenchHoldParams p_;
  std::uint64_t applied_seq_ = 0;  // tick of the wrench applied now
  bool applied_ = false;
};

}  // namespace avf::robot
