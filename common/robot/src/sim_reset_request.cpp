#include "avf/robot/sim_reset_request.hpp"

namespace avf::robot {

const char* SimResetRequest::text(Outcome outcome) {
  switch (outcome) {
    case Outcome::kDone: return "robot at its start pose";
    case Outcome::kNotIdle:
      return "refused: the driver is not idle (the pedal is pressed, or it is in SAFE or FAULT)";
    case Outcome::kNotSimulation: return "refused: the backend is not the simulation";
    case Outcome::kRestartFailed: return "refused: the restart failed";
  }
  return "refused";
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
