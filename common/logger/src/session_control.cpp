#include "avf/logger/session_control.hpp"

#include <cmath>

namespace avf::logger {

CommandResult apply(SessionLogger& logger, const LoggerCommand& command, const ReferenceProvider& reference,
                    const RobotFaultWatch* fault) {
  switch (command.kind) {
    case LoggerCommand::Kind::kSessionStart: return logger.start_session(command.text);
    case LoggerCommand::Kind::kSessionStop: return logger.stop_session();
    case LoggerCommand::Kind::kTrialStart:
      if (fault != nullptr && fault->in_fault()) {
        return {false, "refused: robot-driver is in FAULT (since tick " + std::to_string(fault->entry_tick()) +
                           "; its diagnostic robot_fault says why): no trial starts until it is cleared (the tool "
                           "back through the trocar with the pedal released; in simulation `vfctl robot reset`)"};
      }
      return logger.start_trial(command.trial);
    case LoggerCommand::Kind::kTrialStop: return logger.stop_trial(command.text, reference);
  }
  return {false, "unknown logger command"};
}

std::optional<CommandResult> abort_trial_for_fault(SessionLogger& logger, std::uint64_t tick,
                                                   const ReferenceProvider& reference) {
  const SessionStatus st = logger.status();
  if (!st.trial_active) return std::nullopt;
  return logger.stop_trial("aborted", reference,
                           "robot-driver entered FAULT at tick " + std::to_string(tick) +
                               " (its diagnostic robot_fault says why); the trial is no trial of the fixture");
}

std::string status_line(const SessionStatus& s, const WriterStats& st) {
  std::string out = s.session_id.empty() ? "no session" : "session " + s.session_id;
  if (s.trial_active) {
    out += ", trial " + std::to_string(s.trial_id) + " (" + s.subject + ", task " + std::to_string(s.task) + ", " +
           s.condition + ")";
  }
  out += "; " + std::to_string(st.rows_written) + " rows, " + std::to_string(st.total.missing) + " missing";
  return out;
}

std::vector<std::pair<std::string, std::uint64_t>> counters(const WriterStats& st,
                                                           const std::vector<TableSchema>& tables,
                                                           std::uint32_t trial_id) {
  std::vector<std::pair<std::string, std::uint64_t>> c = {
      {"rows_written", st.rows_written},
      {"batches", st.batches},
      {"batch_rows_last", st.last_batch_rows},
      {"batch_rows_max", st.max_batch_rows},
      {"commit_ms_max", static_cast<std::uint64_t>(std::ceil(st.max_commit_ms))},
      {"queue_high_water", st.queue_high_water},
      {"queue_overflow", st.queue_overflow},
      {"commit_errors", st.commit_errors},
      {"discarded_no_session", st.discarded_no_session},
      {"received_total", st.total.received},
      {"missing_total", st.total.missing},
      {"gaps_total", st.total.gaps},
      {"out_of_order_total", st.total.out_of_order},
      {"duplicates_dropped", st.total.duplicates},
      // Publishers' writers the logger heard and then lost (a killed or stopped
      // publisher), and streams whose seq started again (a restart upstream).
      {"writers_lost_total", st.total.writers_lost},
      {"seq_restarts_total", st.total.seq_restarts},
  };
  // The three streams whose loss matters most (the 1 kHz control loop) get their own.
  for (std::uint32_t i = 0; i < tables.size() && i < st.per_table.size(); ++i) {
    const auto& name = tables[i].name;
    if (name == "robot_state" || name == "fixture_command" || name == "fixture_state") {
      c.emplace_back(name + "_received", st.per_table[i].received);
      c.emplace_back(name + "_missing", st.per_table[i].missing);
    }
  }
  c.emplace_back("trial_id", trial_id);
  return c;
}

}  // namespace avf::logger
