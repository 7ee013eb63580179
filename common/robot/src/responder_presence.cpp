#include "avf/robot/responder_presence.hpp"

#include <cstdlib>

namespace avf::robot {

const char* to_string(ResponderPresence::State s) {
  switch (s) {
    case ResponderPresence::State::kPresent: return "present";
    case ResponderPresence::State::kUnmatched: return "unmatched";
    case ResponderPresence::State::kSilent: return "silent";
    case ResponderPresence::State::kLapsed: return "lapsed";
  }
  return "?";
}

void ResponderPresence::configure(const ResponderPresenceParams& params) {
  // The configuration validates these (robot_driver.lockstep_*); a caller passing others
  // has broken an invariant.
  if (params.gone_wait_ns < 0 || params.gone_wait_ns > params.full_wait_ns || params.timeouts_to_gone < 1) std::abort();
  params_ = params;
  state_ = State::kPresent;
  matched_ = 0;
  alive_ = 0;
  events_ = 0;
  seen_events_ = false;
  timeouts_ = 0;
  gone_entries_ = 0;
}

void ResponderPresence::set_present() {
  state_ = State::kPresent;
  timeouts_ = 0;
}

void ResponderPresence::set_gone(State why) {
  if (state_ == State::kPresent) ++gone_entries_;
  state_ = why;
}

bool ResponderPresence::observe_alive(std::size_t alive_writers) {
  if (alive_writers < alive_ && alive_writers == 0) {
    set_gone(State::kLapsed);
  } else if (alive_writers > alive_) {
    set_present();  // liveliness back (SIGCONT), or a restarted peer's writer asserted it
  }
  alive_ = alive_writers;
  return gone();
}

std::int64_t ResponderPresence::begin_tick(std::size_t matched_writers, std::uint32_t events) {
  // A sample since the last look (a late answer to the previous tick): the peer lives.
  if (seen_events_ && events != events_) set_present();
  events_ = events;
  seen_events_ = true;
  if (matched_writers == 0) {
    set_gone(State::kUnmatched);
  } else if (matched_writers > matched_) {
    set_present();  // a writer appeared: a restarted peer gets the full wait again
  }
  matched_ = matched_writers;
  return wait_ns();
}

void ResponderPresence::end_tick(bool answered, std::uint32_t events) {
  const bool heard = answered || (seen_events_ && events != events_);
  events_ = events;
  seen_events_ = true;
  if (heard) {
    set_present();
    return;
  }
  // Only a full wait that heard nothing counts: the short ones of a gone peer prove nothing.
  if (state_ == State::kPresent && ++timeouts_ >= params_.timeouts_to_gone) set_gone(State::kSilent);
}

}  // namespace avf::robot
