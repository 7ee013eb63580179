// The experiment-logger's control side without DDS: the session and trial commands it
// obeys, the line it shows in its heartbeat and the counters it reports. The service
// converts SessionCommand messages into LoggerCommand (avf/dds/session_msg.hpp) and runs
// them on its main thread (SessionLogger's control methods want one thread at a time).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "avf/logger/robot_fault_watch.hpp"
#include "avf/logger/session_logger.hpp"

namespace avf::logger {

struct LoggerCommand {
  enum class Kind { kSessionStart, kSessionStop, kTrialStart, kTrialStop };
  Kind kind = Kind::kSessionStart;
  std::string text;      // session start: the session id ("" generated); trial stop: the outcome
  TrialRequest trial;    // trial start
};

// Runs `command` on `logger`; trial stops take their metrics reference from `reference`.
// With `fault` (the robot's mode), a trial start while the robot is in FAULT is refused
// with the reason.
CommandResult apply(SessionLogger& logger, const LoggerCommand& command, const ReferenceProvider& reference,
                    const RobotFaultWatch* fault = nullptr);

// The robot entered FAULT at `tick`: the running trial, if any, stops as "aborted" with
// that reason (in its summary and the trial_stop event). nullopt when no trial ran.
std::optional<CommandResult> abort_trial_for_fault(SessionLogger& logger, std::uint64_t tick,
                                                   const ReferenceProvider& reference);

// "session S, trial N (subject, task T, condition); R rows, M missing" or "no session; ...".
std::string status_line(const SessionStatus& status, const WriterStats& stats);

// The heartbeat counters (name, value): the writer's totals, the queue, the sequence
// gaps, per-table received/missing for the three control streams, the trial id.
std::vector<std::pair<std::string, std::uint64_t>> counters(const WriterStats& stats,
                                                           const std::vector<TableSchema>& tables,
                                                           std::uint32_t trial_id);

}  // namespace avf::logger
