#include "avf/robot/input_drop.hpp"

#include <array>

namespace avf::robot {

namespace {
constexpr std::array<const char*, 3> kNames{"fixture_command", "hand_wrench", "pedal"};
}  // namespace

const char* to_string(DriverInput input) { return kNames.at(static_cast<std::size_t>(input)); }

bool parse_driver_input(std::string_view name, DriverInput& input) {
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (name == kNames[i]) {
      input = static_cast<DriverInput>(i);
      return true;
    }
  }
  return false;
}

bool InputDrop::request(std::uint64_t command_id, DriverInput input, std::uint64_t ticks) {
  if (ticks == 0 || state_.load(std::memory_order_acquire) != kIdle) return false;
  command_id_.store(command_id, std::memory_order_relaxed);
  input_.store(static_cast<std::uint8_t>(input), std::memory_order_relaxed);
  ticks_.store(ticks, std::memory_order_relaxed);
  discarded_.store(0, std::memory_order_relaxed);
  state_.store(kPending, std::memory_order_release);  // publishes the fields above
  return true;
}

bool InputDrop::take_done(Done& done) {
  if (state_.load(std::memory_order_acquire) != kDone) return false;
  done.command_id = command_id_.load(std::memory_order_relaxed);
  done.input = static_cast<DriverInput>(input_.load(std::memory_order_relaxed));
  done.from_tick = from_.load(std::memory_order_relaxed);
  done.until_tick = until_.load(std::memory_order_relaxed);
  done.discarded = discarded_.load(std::memory_order_relaxed);
  state_.store(kIdle, std::memory_order_release);
  return true;
}

}  // namespace avf::robot
