#include "avf/dds/command_responder.hpp"

#include <algorithm>
#include <array>

#include "avf/dds/session_msg.hpp"

namespace avf::dds {

namespace {

struct KindInfo {
  msg::CommandKind kind;
  const char* name;
  const char* owner;
};

// One row per CommandKind of idl/Session.idl.
constexpr std::array<KindInfo, 15> kKinds{{
    {msg::COMMAND_SESSION_START, "session-start", "experiment-logger"},
    {msg::COMMAND_SESSION_STOP, "session-stop", "experiment-logger"},
    {msg::COMMAND_TRIAL_START, "trial-start", "experiment-logger"},
    {msg::COMMAND_TRIAL_STOP, "trial-stop", "experiment-logger"},
    {msg::COMMAND_PATH_RECORD_START, "path-record-start", "path-server"},
    {msg::COMMAND_PATH_RECORD_STOP, "path-record-stop", "path-server"},
    {msg::COMMAND_PATH_SELECT, "path-select", "path-server"},
    {msg::COMMAND_PATH_DELETE, "path-delete", "path-server"},
    {msg::COMMAND_PATH_IMPORT, "path-import", "path-server"},
    {msg::COMMAND_EMG_CALIBRATE_REST, "emg-calibrate-rest", "intent-estimator"},
    {msg::COMMAND_EMG_CALIBRATE_MVC, "emg-calibrate-mvc", "intent-estimator"},
    {msg::COMMAND_FIXTURE_ENABLE, "fixture-enable", "fixture-controller"},
    {msg::COMMAND_PARAMETERS_RESET, "parameters-reset", "fixture-controller"},
    {msg::COMMAND_SIM_RESET_ROBOT, "sim-reset-robot", "robot-driver"},
    {msg::COMMAND_SIM_DROP_INPUT, "sim-drop-input", "robot-driver"},
}};

const KindInfo* info(msg::CommandKind k) {
  for (const auto& i : kKinds) if (i.kind == k) return &i;
  return nullptr;
}

}  // namespace

const char* command_owner(msg::CommandKind kind) {
  const auto* i = info(kind);
  return i ? i->owner : nullptr;
}

std::string command_kind_name(msg::CommandKind kind) {
  const auto* i = info(kind);
  return i ? i->name : "kind " + std::to_string(static_cast<std::int64_t>(kind));
}

bool command_service_known(const std::string& name) {
  return std::any_of(kKinds.begin(), kKinds.end(), [&](const KindInfo& i) { return name == i.owner; });
}

ReplyCache::Entry* ReplyCache::find(std::uint64_t id) {
  for (auto& e : entries_) if (e.id == id) return &e;
  return nullptr;
}

ReplyCache::Seen ReplyCache::begin(std::uint64_t id, msg::CommandReply* reply) {
  std::lock_guard lock(mutex_);
  if (auto* e = find(id)) {
    if (!e->answered) return Seen::kPending;
    if (reply) *reply = e->reply;
    return Seen::kAnswered;
  }
  entries_.push_back({id, false, {}});
  if (entries_.size() > capacity_) entries_.pop_front();
  return Seen::kNew;
}

bool ReplyCache::answer(const msg::CommandReply& reply) {
  std::lock_guard lock(mutex_);
  auto* e = find(reply.command_id());
  if (e == nullptr) {
    entries_.push_back({reply.command_id(), false, {}});
    if (entries_.size() > capacity_) entries_.pop_front();
    e = &entries_.back();
  }
  if (e->answered) return false;
  e->answered = true;
  e->reply = reply;
  return true;
}

CommandResponder::CommandResponder(Participant& p, std::string service, std::vector<msg::CommandKind> kinds,
                                   Handler handler, OnRefusal on_refusal, ResponderOptions options)
    : service_(std::move(service)),
      kinds_(std::move(kinds)),
      handler_(std::move(handler)),
      on_refusal_(std::move(on_refusal)),
      options_(options),
      writer_(p),
      reader_(p, [this](const msg::SessionCommand& c, const auto&) { on_command(c); }) {}

void CommandResponder::send(const msg::CommandReply& r) {
  std::lock_guard lock(write_mutex_);
  writer_.write(r);
}

void CommandResponder::reply(std::uint64_t command_id, bool ok, const std::string& message) {
  const auto r = reply_to(command_id, service_, ok, message);
  if (!cache_.answer(r)) return;
  (ok ? answered_ : refused_).fetch_add(1, std::memory_order_relaxed);
  send(r);
}

void CommandResponder::on_command(const msg::SessionCommand& c) {
  const std::string target = c.target().to_string();
  const char* owner = command_owner(c.kind());
  const bool for_me = target.empty() ? (owner != nullptr && service_ == owner) : target == service_;
  // Nobody else will answer these: the session owner refuses them.
  const bool unowned = target.empty() ? owner == nullptr : !command_service_known(target);
  if (!for_me && !(unowned && options_.answer_unowned)) return;

  msg::CommandReply earlier;
  switch (cache_.begin(c.command_id(), &earlier)) {
    case ReplyCache::Seen::kAnswered:
      repeats_.fetch_add(1, std::memory_order_relaxed);
      send(earlier);  // the sender missed it, or retried before it arrived
      return;
    case ReplyCache::Seen::kPending:
      repeats_.fetch_add(1, std::memory_order_relaxed);
      return;  // being carried out: its reply follows
    case ReplyCache::Seen::kNew: break;
  }

  std::string refusal;
  if (!for_me) {
    refusal = owner == nullptr && target.empty()
                  ? "unknown command " + command_kind_name(c.kind()) + ": no service handles it"
                  : "no service named '" + target.substr(0, 64) + "' answers commands";
  } else if (std::find(kinds_.begin(), kinds_.end(), c.kind()) == kinds_.end()) {
    refusal = service_ + " does not handle command " + command_kind_name(c.kind()) +
              (owner ? std::string(" (") + owner + " does)" : std::string());
  }
  if (!refusal.empty()) {
    if (on_refusal_) on_refusal_(c, refusal);
    reply(c.command_id(), false, refusal);
    return;
  }
  std::optional<Answer> a;
  try {
    a = handler_(c);
  } catch (const std::exception& e) {
    a = Answer{false, std::string("failed: ") + e.what()};
  }
  if (a) reply(c.command_id(), a->ok, a->message);
}

}  // namespace avf::dds
