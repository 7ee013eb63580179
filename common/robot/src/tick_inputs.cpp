#include "avf/robot/tick_inputs.hpp"

namespace avf::robot {

void TickInputs::begin(std::uint64_t tick, bool wrench_expected) {
  tick_ = tick;
  wrench_expected_ = wrench_expected;
  have_command_ = false;
  have_wrench_ = false;
}

bool TickInputs::offer_command(std::uint64_t seq) {
  if (seq == tick_) have_command_ = true;
  return have_command_;
}

bool TickInputs::offer_wrench(std::uint64_t seq) {
  if (seq == tick_) have_wrench_ = true;
  return have_wrench_;
}

TickInputs::Next TickInputs::next() const {
  if (!have_command_) return Next::kCommand;
  return wrench_missed() ? Next::kHandWrench : Next::kNothing;
}

std::uint32_t TickInputs::missed_inputs() const {
  return (have_command_ ? 0u : kMissedCommand) | (wrench_missed() ? kMissedHandWrench : 0u);
}

FixtureCommandInput TickInputs::command_input(const FixtureCommandSample& command) const {
  if (!have_command_) return {};
  return {.received = true,
          .seq = command.seq,
          .f_ve = Eigen::Vector3d(command.f_ve),
          .engaged = command.engaged};
}

}  // namespace avf::robot
