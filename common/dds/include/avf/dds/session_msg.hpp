// Converters of the session topics (SessionCommand, CommandReply, SessionState) and of
// the Path sample the logger keeps for its trial metrics, between the IDL structs and
// the logger core's types (avf/logger/session_control.hpp, trial_reference.hpp).
#pragma once

#include <optional>
#include <string>

#include "avf/dds/types.hpp"
#include "avf/logger/session_control.hpp"
#include "avf/logger/trial_reference.hpp"

namespace avf::dds {

// "none", "free", "vf" (an unknown value: "none").
const char* condition_name(msg::TrialCondition c);
// The inverse: "free", "vf", anything else CONDITION_NONE.
msg::TrialCondition condition_from_name(const std::string& name);

// The answer to the command `command_id` from `responder`, stamped now (wall clock); the message is
// cut to the field's 511 characters.
msg::CommandReply reply_to(std::uint64_t command_id, const std::string& responder, bool ok,
                           const std::string& message);

// The latched SessionState of `status`, stamped now; strings cut to their fields.
void session_state_to_msg(const logger::SessionStatus& status, msg::SessionState& out);

// The session and trial commands experiment-logger obeys: nullopt for other kinds and
// for commands addressed to another service (a non-empty target).
std::optional<logger::LoggerCommand> logger_command_from_msg(const msg::SessionCommand& c);

// The Path sample as a metrics reference candidate: nullopt if it has fewer than two
// samples (no path published), else the converted path or the conversion's error.
std::optional<logger::TopicPath> topic_path_from_msg(const msg::Path& m);

}  // namespace avf::dds
