#include "avf/robot/sim_reset_request.hpp"

namespace avf::robot {

const char* SimResetRequest::text(Outcome outcome) {
  switch (outcome) {
    case Outcome::kDone: return "robot at its start pose";
    case Outcome::kNotIdle:
      return "refused: the driver is not idle (the pedal is pressed, or it is in SAFE)";
    case Outcome::kNotSimulation: return "refused: the backend is not the simulation";
    case Outcome::kRestartFailed: return "refused: the restart failed";
    case Outcome::kFaultEnabled:
      return "refused: the driver is in FAULT and the pedal is pressed; release the pedal, then reset";
  }
  return "refused";
}

std::string SimResetRequest::message(Outcome outcome) const {
  std::string m = text(outcome);
  const char* why = reason_.load();
  if (outcome == Outcome::kRestartFailed && why != nullptr && *why != '\0') m += std::string(": ") + why;
  return m;
}

void SimResetRequest::request(std::uint64_t command_id) { requested_id_.store(command_id == 0 ? 1 : command_id); }

bool SimResetRequest::take_outcome(std::uint64_t& command_id, Outcome& outcome) {
  const std::uint64_t id = done_id_.exchange(0);
  if (id == 0) return false;
  command_id = id;
  outcome = static_cast<Outcome>(outcome_.load());
  return true;
}

}  // namespace avf::robot
