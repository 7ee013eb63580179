// A stamp stream continued across a restart of its source. The simulated lab's time is
// robot-driver's simulated plant time: it starts at 0 when the driver starts, so a
// driver restarted by the supervisor in the middle of a trial sends stamps from 0 again.
// Whatever schedules on those stamps (the simulated surgeon's plan, the pedal and drive
// periods, myo-bridge's simulated EMG clock) would stand still until the new clock
// caught up with the old one: as long as the old driver had run. A consumer passes each
// stamp through continue_stamp(): a stamp earlier than the last one (the source went
// back: it restarted) shifts it and every later one so that the stream goes on one step
// (the last step seen) after the last stamp. Equal and later stamps pass unchanged but
// for the shift. Pure, no allocation; one thread.
#pragma once

#include <cstdint>

namespace avf {

class ContinuedClock {
 public:
  std::int64_t continue_stamp(std::int64_t source_ns) {
    std::int64_t t = source_ns + offset_;
    if (have_ && t < last_) {
      offset_ += last_ + step_ - t;
      t = last_ + step_;
      ++restarts_;
    } else if (have_ && t > last_) {
      step_ = t - last_;
    }
    last_ = t;
    have_ = true;
    return t;
  }
  std::int64_t offset_ns() const { return offset_; }
  std::uint64_t restarts() const { return restarts_; }

 private:
  bool have_ = false;
  std::int64_t last_ = 0, offset_ = 0;
  std::int64_t step_ = 1'000'000;  // until two stamps have been seen: 1 ms, robot-driver's period
  std::uint64_t restarts_ = 0;
};

}  // namespace avf
