// Fault injection (simulation only, robot_driver.sim.fault_injection): the samples of one
// robot-driver input discarded for a window of ticks, as if lost in transit, for the
// fault matrix (docs/reliability.md, "Fault matrix"; tests/lab/fault_matrix.sh).
// COMMAND_SIM_DROP_INPUT asks for it (text: the input, value: seconds). The samples are
// discarded in the input's listener, before its mailbox, so the tick sees exactly what a
// lost sample gives: nothing arrived (a missed command and the watchdog, the wrench held
// then released, the pedal's timeout), and in lockstep the full wait, then the short one
// once the peer looks silent (ResponderPresence).
//
// Three threads, no lock:
//   request()    the command listener: a window of `ticks` ticks of one input
//   begin_tick() the control thread, before tick seq publishes its state: a pending
//                window starts at seq (no sample for seq can have arrived yet); a running
//                one stops at its end and drains: a sample of the window that comes late
//                (after its tick gave up waiting) is still the window's, discarded and
//                counted. A peer sends its samples in order on a reliable topic, so the
//                first sample of a tick after the window (seen by discard()) means every
//                sample of the window has come: the window is done. A peer that sends
//                nothing more ends the drain after as many ticks as the window had
//   discard()    the input's listener: whether this sample is dropped (counted)
//   take_done()  the reply thread: the command id, the ticks and the count to answer
// The control thread and the listeners only load, store and add atomics.
#pragma once

#include <atomic>
#include <cstdint>
#include <string_view>

namespace avf::robot {

enum class DriverInput : std::uint8_t { kFixtureCommand = 0, kHandWrench = 1, kPedal = 2 };

// "fixture_command", "hand_wrench", "pedal" (the topics' last names).
const char* to_string(DriverInput input);
// false if `name` is none of to_string()'s names.
bool parse_driver_input(std::string_view name, DriverInput& input);

class InputDrop {
 public:
  struct Done {
    std::uint64_t command_id = 0;
    DriverInput input = DriverInput::kFixtureCommand;
    std::uint64_t from_tick = 0;   // first tick whose samples were discarded
    std::uint64_t until_tick = 0;  // first tick after the window
    std::uint64_t discarded = 0;   // samples discarded
  };

  // Listener thread. false (nothing changes) while another window is pending, running or
  // not yet answered: one at a time. `ticks` >= 1.
  bool request(std::uint64_t command_id, DriverInput input, std::uint64_t ticks);

  // Control thread, at the start of tick `seq`, before its state is published.
  void begin_tick(std::uint64_t seq) {
    const auto s = state_.load(std::memory_order_acquire);
    if (s == kPending) {
      from_.store(seq, std::memory_order_relaxed);
      until_.store(seq + ticks_.load(std::memory_order_relaxed), std::memory_order_relaxed);
      state_.store(kActive, std::memory_order_release);
    } else if (s == kActive && seq >= until_.load(std::memory_order_relaxed)) {
      state_.store(kDraining, std::memory_order_release);
    } else if (s == kDraining &&
               seq >= until_.load(std::memory_order_relaxed) + ticks_.load(std::memory_order_relaxed)) {
      finish_drain();
    }
  }

  // An input's listener: true if the sample of `input` for tick `seq` (its seq for the
  // command and the wrench, the current tick for the pedal) is to be dropped.
  bool discard(DriverInput input, std::uint64_t seq) {
    const auto s = state_.load(std::memory_order_acquire);
    if (s != kActive && s != kDraining) return false;
    if (input_.load(std::memory_order_relaxed) != static_cast<std::uint8_t>(input)) return false;
    if (seq >= until_.load(std::memory_order_relaxed)) {
      if (s == kDraining) finish_drain();  // the peer is past the window: nothing of it is on its way
      return false;
    }
    if (seq < from_.load(std::memory_order_relaxed)) return false;
    discarded_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  // Reply thread: false if no window has ended since the last call.
  bool take_done(Done& done);

 private:
  enum : std::uint8_t { kIdle, kPending, kActive, kDraining, kDone };
  void finish_drain() {
    std::uint8_t expected = kDraining;  // the control thread or a listener, whichever comes first
    state_.compare_exchange_strong(expected, kDone, std::memory_order_acq_rel);
  }
  std::atomic<std::uint8_t> state_{kIdle};
  std::atomic<std::uint8_t> input_{0};
  std::atomic<std::uint64_t> command_id_{0}, ticks_{0}, from_{0}, until_{0}, discarded_{0};
};

}  // namespace avf::robot
