// The operator's enable from the Pedal topic (robot-driver; docs/robot.md, "Inputs"):
// the fixture force is rendered only while the newest pedal sample says pressed and the
// pedal has been heard within the pedal timeout (monotonic clock of this machine: a pedal
// is a device, it is not simulated). With enable_source "always" the enable is held.
//
// Lockstep: sim-operator writes its pedal while answering the state of tick k, stamped
// with that state's time, so the sample may arrive before or after tick k's other
// inputs. A sample stamped with the current tick's time therefore takes effect from the
// next tick, always; any other stamp (a real pedal's wall clock) at once. The run does
// not depend on which transport was faster.
//
// One thread (the control thread) calls update(); nothing allocates or throws.
#pragma once

#include <cstdint>

namespace avf::robot {

// A pedal sample as the listener hands it over (trivially copyable, for a Mailbox).
struct PedalSample {
  bool pressed = false;
  std::int64_t received_ns = 0;  // monotonic clock when the listener took it
  std::int64_t stamp_ns = 0;     // the sender's stamp
};

struct PedalGateParams {
  bool use_pedal = true;                      // false: enable_source "always"
  bool lockstep = false;                      // the same-stamp rule above
  std::int64_t timeout_ns = 1'000'000'000;    // silent longer: released [ns], > 0
};

class PedalGate {
 public:
  void configure(const PedalGateParams& params);
  // Back to "never heard" (released).
  void reset();

  // One tick. `newest`: the newest sample the listener handed over, nullptr while none
  // has arrived; `tick_stamp_ns`: the stamp of this tick's RobotState; `now_ns`: the
  // monotonic clock now. Returns the enable for this tick.
  bool update(const PedalSample* newest, std::int64_t tick_stamp_ns, std::int64_t now_ns);

  // The pressed state in use (after the lockstep rule), whatever the timeout says.
  bool pressed() const { return pressed_; }

 private:
  PedalGateParams p_;
  bool pressed_ = false;
  std::int64_t alive_ns_ = 0;  // arrival of the newest sample; 0: never heard
};

}  // namespace avf::robot
