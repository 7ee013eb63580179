// Whether the peer that answers every robot-driver tick is there, and so how long a tick
// waits for it (ARCHITECTURE.md, Timing; docs/robot.md, "Clocks"). One instance per
// input: the FixtureCommand's publisher (fixture-controller), and in simulation the
// HandWrench's (sim-operator).
//
// Why: in lockstep a tick waits up to lockstep_timeout_s of wall clock for its input, so
// that a peer descheduled on a loaded machine misses nothing and the run stays
// repeatable. A dead peer would cost that whole wait on every tick, and the watchdog's
// missed_ticks_to_safe ticks would take as many seconds: the lockstep lab would never
// see its watchdog act. Once the peer is known to be gone, a tick waits only gone_wait
// (a few ms); the ticks keep their simulated time, so SAFE still comes after exactly
// missed_ticks_to_safe missed ticks, within a fraction of a second of wall clock.
//
//   gone     no writer is matched (the peer's participant lease ran out, or it never
//            came: kUnmatched), or its writers' liveliness lapsed (the alive count fell
//            to 0: the process was stopped or killed, and its writer's liveliness lease,
//            far shorter than the participant lease, ran out: kLapsed; seen also in the
//            middle of a wait, which then ends), or timeouts_to_gone ticks in a row
//            waited the full wait and heard nothing at all from it (kSilent);
//   present  a writer matched that was not before (the matched count rose), a writer's
//            liveliness came back (the alive count rose), or any new sample of the
//            input arrived, even one for an earlier tick (a late peer is alive): the
//            full wait again.
//
// Why liveliness: a process that is merely slow (a loaded machine) keeps asserting its
// liveliness from a middleware thread, and keeps the full wait; one that is stopped or
// dead cannot, and is found gone after the lease (0.3 s in configs/qos), not after
// timeouts_to_gone full waits. So a SIGSTOPped or killed fixture-controller gives SAFE in
// lockstep before a supervisor restart (0.6-1 s) or a SIGCONT hides it.
//
// Per tick, on the control thread:
//   observe_alive(reader.alive_writers())                     before the wait, and
//                                                             between slices of it
//   wait_ns = begin_tick(matched_writers, mailbox.events())   before the wait
//   end_tick(answered, mailbox.events())                      after it
// where events is the input mailbox's put() count (avf/core/mailbox.hpp) and answered
// says the tick got its own sample (or expected none). Nothing here allocates, locks or
// throws.
#pragma once

#include <cstddef>
#include <cstdint>

namespace avf::robot {

struct ResponderPresenceParams {
  std::int64_t full_wait_ns = 100'000'000;  // while the peer is present [ns]
  std::int64_t gone_wait_ns = 10'000'000;   // while it is gone, <= full_wait_ns [ns]
  std::int64_t timeouts_to_gone = 2;        // full waits in a row with nothing heard, >= 1
};

class ResponderPresence {
 public:
  enum class State : std::uint8_t { kPresent, kUnmatched, kSilent, kLapsed };

  // Precondition: 0 <= gone_wait_ns <= full_wait_ns, timeouts_to_gone >= 1 (the service's
  // configuration checks them); otherwise aborts (a broken invariant). Starts present.
  void configure(const ResponderPresenceParams& params);

  // The reader's alive writers (liveliness): a fall to 0 makes the peer gone (kLapsed), a
  // rise makes it present. Only a fall counts, never a count that was 0 from the start: a
  // writer is matched before its first liveliness assertion arrives. Returns gone().
  bool observe_alive(std::size_t alive_writers);

  // Before the tick's wait: the reader's matched writers and the mailbox's put() count.
  // Returns this tick's wait [ns] (full_wait_ns or gone_wait_ns).
  std::int64_t begin_tick(std::size_t matched_writers, std::uint32_t events);

  // After the wait: `answered` is true if the tick got its own sample (or expected none).
  void end_tick(bool answered, std::uint32_t events);

  State state() const { return state_; }
  bool gone() const { return state_ != State::kPresent; }
  std::int64_t wait_ns() const { return gone() ? params_.gone_wait_ns : params_.full_wait_ns; }
  // How often the peer was found gone (present -> gone), for the counters.
  std::uint64_t gone_entries() const { return gone_entries_; }

 private:
  void set_present();
  void set_gone(State why);

  ResponderPresenceParams params_;
  State state_ = State::kPresent;
  std::size_t matched_ = 0;       // matched writers at the previous begin_tick()
  std::size_t alive_ = 0;         // alive writers at the previous observe_alive()
  std::uint32_t events_ = 0;      // mailbox put() count last seen
  bool seen_events_ = false;      // events_ holds a count read from the mailbox
  std::int64_t timeouts_ = 0;     // full waits in a row that heard nothing
  std::uint64_t gone_entries_ = 0;
};

const char* to_string(ResponderPresence::State s);

}  // namespace avf::robot
