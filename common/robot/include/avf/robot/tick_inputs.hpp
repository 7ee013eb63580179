// What one robot-driver tick waits for, and what it missed (ARCHITECTURE.md, Timing;
// docs/robot.md, "Inputs and their checks"): the FixtureCommand carrying the tick's seq,
// and, while a hand-wrench publisher is matched and hand_wrench.wait is set, the
// HandWrench carrying it. A sample for another tick never counts (a late one belongs to
// a tick that has gone on).
//
//   begin(tick, wrench_expected)    at the start of the wait
//   wait(...)                       reads the two mailboxes, sleeps on the one still
//                                   missing (the command first), until complete() or the
//                                   deadline (one, or one per input: ResponderPresence);
//                                   or offer_command()/offer_wrench() by hand
//   wait_watching(...)              the same with each input's deadline from its
//                                   ResponderPresence, in slices between which each
//                                   peer's liveliness is looked at again
//   missed_inputs()                 the kMissed* bits, published with the next state
//   wait_tick_zero(...)             the handshake on tick 0 before the clock starts
//
// The wait never takes a lock: the mailboxes are sequence locks with a futex to sleep
// on (avf/core/mailbox.hpp). Nothing allocates or throws. One thread uses an instance.
#pragma once

#include <Eigen/Core>

#include <cstdint>

#include <algorithm>

#include "avf/core/mailbox.hpp"
#include "avf/core/periodic_loop.hpp"
#include "avf/robot/driver.hpp"
#include "avf/robot/responder_presence.hpp"

namespace avf::robot {

// RobotState.missed_inputs bits (the values of idl/Robot.idl's ROBOT_MISSED_*).
enum MissedInput : std::uint32_t {
  kMissedCommand = 1u << 0,     // the tick ran without its own FixtureCommand
  kMissedHandWrench = 1u << 1,  // the tick ran without its own HandWrench (simulation)
};

// A FixtureCommand as the listener hands it over (trivially copyable, for a Mailbox).
struct FixtureCommandSample {
  std::uint64_t seq = 0;  // the tick it answers
  double f_ve[3] = {};    // robot force at the tip, base frame [N]
  bool engaged = false;
};

class TickInputs {
 public:
  // What to sleep on while the inputs are incomplete.
  enum class Next { kNothing, kCommand, kHandWrench };

  void begin(std::uint64_t tick, bool wrench_expected);

  // The newest sample's seq: true (and from then on have_*()) if it is this tick's.
  bool offer_command(std::uint64_t seq);
  bool offer_wrench(std::uint64_t seq);

  std::uint64_t tick() const { return tick_; }
  bool wrench_expected() const { return wrench_expected_; }
  bool have_command() const { return have_command_; }
  bool have_wrench() const { return have_wrench_; }
  bool wrench_missed() const { return wrench_expected_ && !have_wrench_; }
  // This tick's command is in, and its wrench if one is expected.
  bool complete() const { return have_command_ && !wrench_missed(); }
  Next next() const;
  std::uint32_t missed_inputs() const;

  // What the driver gets: `command` if it is this tick's, else "none received".
  FixtureCommandInput command_input(const FixtureCommandSample& command) const;

  // Reads the mailboxes into `command` / `wrench` until complete() or the absolute
  // CLOCK_MONOTONIC time `deadline_ns` (avf::monotonic_ns()). `command` and `wrench`
  // hold this tick's samples where have_command() / have_wrench() say so; otherwise
  // whatever was read last. Wrench: any trivially copyable type with a `seq`.
  template <class Wrench>
  void wait(const Mailbox<FixtureCommandSample>& commands, FixtureCommandSample& command,
            const Mailbox<Wrench>& wrenches, Wrench& wrench, std::int64_t deadline_ns) {
    wait(commands, command, wrenches, wrench, deadline_ns, deadline_ns);
  }

  // The same with a deadline per input (ResponderPresence: a peer known to be gone is
  // waited for briefly, the other one fully): returns once complete(), or once the
  // deadline of every input still missing has passed. With equal deadlines it is the
  // wait above. It sleeps on the command while the command is missing and its deadline
  // ahead, else on the wrench.
  template <class Wrench>
  void wait(const Mailbox<FixtureCommandSample>& commands, FixtureCommandSample& command,
            const Mailbox<Wrench>& wrenches, Wrench& wrench, std::int64_t command_deadline_ns,
            std::int64_t wrench_deadline_ns) {
    for (;;) {
      // Events first: a put() after the reads below wakes the sleep.
      const std::uint32_t ce = commands.events(), we = wrenches.events();
      if (!have_command_ && commands.read(command)) offer_command(command.seq);
      if (!have_wrench_ && wrenches.read(wrench)) offer_wrench(wrench.seq);
      const std::int64_t now = monotonic_ns();
      const bool wait_command = !have_command_ && now < command_deadline_ns;
      const bool wait_wrench = wrench_missed() && now < wrench_deadline_ns;
      if (!wait_command && !wait_wrench) return;
      if (wait_command) {
        commands.wait_change(ce, command_deadline_ns);
      } else {
        wrenches.wait_change(we, wrench_deadline_ns);
      }
    }
  }

  // wait() with each input's deadline `tick_start_ns` + its presence's wait_ns(), in
  // slices of `slice_ns`: between two, each presence observes its reader's alive writers
  // (`command_alive()`, `wrench_alive()`), so that a peer whose liveliness lapses during
  // a long lockstep wait ends it then, not at its timeout. A real-time wait is shorter
  // than a slice. The caller runs begin_tick() on both presences first, end_tick() after.
  template <class Wrench, class CommandAlive, class WrenchAlive>
  void wait_watching(const Mailbox<FixtureCommandSample>& commands, FixtureCommandSample& command,
                     const Mailbox<Wrench>& wrenches, Wrench& wrench, std::int64_t tick_start_ns,
                     ResponderPresence& command_peer, ResponderPresence& wrench_peer, CommandAlive&& command_alive,
                     WrenchAlive&& wrench_alive, std::int64_t slice_ns) {
    for (;;) {
      const std::int64_t command_deadline = tick_start_ns + command_peer.wait_ns();
      const std::int64_t wrench_deadline = tick_start_ns + wrench_peer.wait_ns();
      const std::int64_t slice_end = monotonic_ns() + slice_ns;
      wait(commands, command, wrenches, wrench, std::min(command_deadline, slice_end),
           std::min(wrench_deadline, slice_end));
      const std::int64_t now = monotonic_ns();
      if (!(!have_command_ && now < command_deadline) && !(wrench_missed() && now < wrench_deadline)) return;
      command_peer.observe_alive(command_alive());
      wrench_peer.observe_alive(wrench_alive());
    }
  }

  // The tick-0 handshake (before the clock starts, while peers are still being
  // discovered): true once the command for tick 0, and its wrench if
  // `wrench_expected()` says one is expected, are the newest samples; false at the
  // absolute CLOCK_MONOTONIC time `deadline_ns`. Unlike wait(), both samples are read
  // afresh and `wrench_expected()` is asked on every attempt, and it sleeps on the
  // command only (a wrench that comes later is seen at the next command or deadline).
  template <class Wrench, class Expected>
  bool wait_tick_zero(const Mailbox<FixtureCommandSample>& commands, FixtureCommandSample& command,
                      const Mailbox<Wrench>& wrenches, Wrench& wrench, Expected&& wrench_expected,
                      std::int64_t deadline_ns) {
    while (monotonic_ns() < deadline_ns) {
      const std::uint32_t ce = commands.events();
      begin(0, wrench_expected());
      if (wrench_expected_ && wrenches.read(wrench)) offer_wrench(wrench.seq);
      if (commands.read(command)) offer_command(command.seq);
      if (complete()) return true;
      commands.wait_change(ce, deadline_ns);
    }
    return false;
  }

 private:
  std::uint64_t tick_ = 0;
  bool wrench_expected_ = false;
  bool have_command_ = false;
  bool have_wrench_ = false;
};

}  // namespace avf::robot
