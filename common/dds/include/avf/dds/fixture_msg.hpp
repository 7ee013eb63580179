// Converters between the fixture's types and its messages (FixtureParameters,
// RobotState in, FixtureCommand and FixtureState out), so fixture-controller's main only
// wires them. Nothing here allocates except params_refusal() on a refused set.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "avf/dds/types.hpp"
#include "avf/fixture/force_budget.hpp"
#include "avf/fixture/path_handoff.hpp"
#include "avf/fixture/virtual_fixture.hpp"

namespace avf::dds {

// --- FixtureParameters (live parameters, latched) ---------------------------------

void params_to_msg(const fixture::FixtureParams& p, std::uint32_t revision, msg::FixtureParameters& m);

// Fields the message does not carry (dt_max) keep `base`'s values. The result is not
// checked: validate() it (the configuration's bounds) before use.
fixture::FixtureParams params_from_msg(const msg::FixtureParameters& m, fixture::FixtureParams base);

// The message field that carries a configuration key (the IDL keeps the paper's k_t,
// d_t and f_max for k_coupling, d_coupling and f_ve_max); the key itself otherwise.
std::string message_field(const std::string& config_key);

// "key: reason; ..." for the diagnostic that refuses a live set, naming the message
// field beside the configuration key where they differ.
std::string params_refusal(const std::vector<config::Issue>& issues);

// The robot's budget as the fixture checks it (validity is ForceBudget::valid()'s).
fixture::ForceBudget budget_from_msg(const msg::ForceBudget& m);

// The reply text of a live set's outcome: the outcome's sentence, then the issues with
// their message fields ("revision 3 refused, keeping revision 2: f_ve_max (field f_max):
// value 45 N exceeds robot-driver's force limit 20 N").
std::string outcome_text(const std::string& message, const std::vector<config::Issue>& issues);

// --- RobotState -> the fixture -------------------------------------------------------

// What the control thread needs of one RobotState. Trivially copyable, so it crosses
// the listener -> control thread Mailbox.
struct RobotStateSample {
  std::uint64_t seq = 0;
  std::int64_t stamp_ns = 0;
  double tip_position[3] = {0, 0, 0};
  double tip_velocity[3] = {0, 0, 0};
  double f_h[3] = {0, 0, 0};
  bool enabled = false;
};

void from_msg(const msg::RobotState& m, RobotStateSample& out);

// Stamp, position, velocity and user force of the fixture's input (gamma, clutch and
// enable come from other topics and are the caller's).
void to_input(const RobotStateSample& s, fixture::FixtureInput& in);

// The same, with the activation and the enable that apply on this tick.
void to_input(const RobotStateSample& s, double gamma, bool clutch_open, bool enabled,
              fixture::FixtureInput& in);

// --- the fixture -> FixtureCommand and FixtureState ---------------------------------

// One tick as telemetry reports it, queued from the control thread to the thread
// that writes FixtureState.
struct FixtureTelemetry {
  std::int64_t stamp_ns = 0;  // of the RobotState answered
  std::uint64_t seq = 0;
  fixture::PathLabel path;
  double gamma = 0;           // activation used on this tick
  fixture::FixtureOutput out;
};

// The answer to RobotState(seq, stamp_ns).
void to_msg(const fixture::FixtureOutput& out, std::int64_t stamp_ns, std::uint64_t seq,
            std::uint32_t path_version, msg::FixtureCommand& m);

void to_msg(const FixtureTelemetry& t, msg::FixtureState& m);

}  // namespace avf::dds
