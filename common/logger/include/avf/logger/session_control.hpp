// The experiment-logger's control side without DDS: the session and trial commands it
// obeys, the line it shows in its heartbeat and the counters it reports. The service
// converts SessionCommand messages into LoggerCommand (avf/dds/session_msg.hpp) and runs
// them on its main thread (SessionLogger's control methods want one thread at a time).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "avf/logger/session_logger.hpp"

namespace avf::logger {

struct LoggerCommand {
  enum class Kind { kSessionStart, kSessionStop, kTrialStart, kTrialStop };
  Kind kind = Kind::kSessionStart;
  std::string text;      // session start: the session id ("" generated); trial stop: the outcome
  TrialRequest trial;    // trial start
};

// Runs `command` on `logger`; trial stops take their metrics reference from `reference`.
CommandResult apply(SessionLogger& logger, const LoggerCommand& command, const ReferenceProvider& reference);

// "session S, trial N (subject, task T, condition); R rows, M missing" or "no session; ...".
std::string status_line(const SessionStatus& status, const WriterStats& stats);

// The heartbeat counters (name, value): the writer's totals, the queue, the sequence
// gaps, per-table received/missing for the three control streams, the trial id.
std::vector<std::pair<std::string, std::uint64_t>> counters(const WriterStats& stats,
                                                           const std::vector<TableSchema>& tables,
                                                           std::uint32_t trial_id);

}  // namespace avf::logger
