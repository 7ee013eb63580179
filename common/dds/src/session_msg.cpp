#include "avf/dds/session_msg.hpp"

#include "avf/core/periodic_loop.hpp"
#include "avf/dds/path_msg.hpp"

namespace avf::dds {

const char* condition_name(msg::TrialCondition c) {
  switch (c) {
    case msg::CONDITION_FREE: return "free";
    case msg::CONDITION_VF: return "vf";
    default: return "none";
  }
}

msg::TrialCondition condition_from_name(const std::string& name) {
  return name == "free" ? msg::CONDITION_FREE : name == "vf" ? msg::CONDITION_VF : msg::CONDITION_NONE;
}

msg::CommandReply reply_to(std::uint64_t command_id, const std::string& responder, bool ok,
                           const std::string& message) {
  msg::CommandReply r;
  r.stamp_ns(wall_clock_ns());
  r.command_id(command_id);
  r.responder(responder);
  r.ok(ok);
  r.message(message.substr(0, 511));
  return r;
}

void session_state_to_msg(const logger::SessionStatus& s, msg::SessionState& m) {
  m.stamp_ns(wall_clock_ns());
  m.session_id(s.session_id.substr(0, 64));
  m.trial_active(s.trial_active);
  m.trial_id(s.trial_id);
  m.subject(s.subject.substr(0, 64));
  m.task(static_cast<std::uint32_t>(s.task));
  m.condition(condition_from_name(s.condition));
  m.trial_started_ns(s.trial_started_ns);
}

std::optional<logger::LoggerCommand> logger_command_from_msg(const msg::SessionCommand& c) {
  using Kind = logger::LoggerCommand::Kind;
  logger::LoggerCommand out;
  switch (c.kind()) {
    case msg::COMMAND_SESSION_START: out.kind = Kind::kSessionStart; break;
    case msg::COMMAND_SESSION_STOP: out.kind = Kind::kSessionStop; break;
    case msg::COMMAND_TRIAL_START: out.kind = Kind::kTrialStart; break;
    case msg::COMMAND_TRIAL_STOP: out.kind = Kind::kTrialStop; break;
    default: return std::nullopt;
  }
  if (c.target().size() != 0 && c.target() != "experiment-logger") return std::nullopt;
  out.text = c.text();
  out.trial = {c.subject().to_string(), static_cast<int>(c.task()), condition_name(c.condition())};
  return out;
}

std::optional<logger::TopicPath> topic_path_from_msg(const msg::Path& m) {
  if (m.samples().size() < 2) return std::nullopt;
  logger::TopicPath t;
  try {
    t.path = path_from_msg(m);
    t.source = "path topic: " + m.path_id().to_string() + " v" + std::to_string(m.version());
  } catch (const std::exception& e) {
    t.error = e.what();
  }
  return t;
}

}  // namespace avf::dds
