// One session's SQLite database (WAL, synchronous=NORMAL): the fixed tables (sessions,
// trials, metrics, gaps, seq_state, events) and one table per topic. Used from one
// thread (SessionLogger's writer thread). Every statement is prepared once.
// Layout: docs/logger.md. Throws SqliteError.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "avf/logger/metrics.hpp"
#include "avf/logger/schema.hpp"
#include "avf/logger/sequence_tracker.hpp"
#include "avf/logger/sqlite.hpp"

namespace avf::logger {

// 2: gaps.estimated and gaps.detail (added to a schema-1 database when it is reopened).
inline constexpr int kSchemaVersion = 2;

struct TrialRecord {
  std::int64_t id = 0;
  std::string session;
  std::string subject;
  int task = 0;
  std::string condition;  // "free" | "vf"
  std::int64_t start_ns = 0;
  std::optional<std::int64_t> end_ns;
  std::string outcome;    // "" while open
};

class SessionDatabase {
 public:
  // Opens `file` (created if missing) for session `session_id`; creates missing tables.
  SessionDatabase(const std::filesystem::path& file, const std::string& session_id,
                  const std::vector<TableSchema>& tables, std::int64_t now_ns);
  bool created() const { return created_; }       // false: an existing database was reopened
  const std::string& session_id() const { return session_id_; }
  const std::filesystem::path& file() const { return db_.file(); }
  Connection& connection() { return db_; }

  void begin() { db_.exec("BEGIN"); }
  void commit() { db_.exec("COMMIT"); }
  void rollback();

  void insert_row(const Row& row);
  void insert_gap(const Gap& gap, std::int64_t detected_ns, std::uint32_t trial);
  void save_seq_state(const std::vector<SequenceTracker::StreamState>& streams);
  std::vector<SequenceTracker::StreamState> load_seq_state();
  void event(std::int64_t stamp_ns, const std::string& kind, const std::string& table,
             double value, const std::string& detail);

  std::int64_t start_trial(const TrialRecord& t);
  void end_trial(std::int64_t id, std::int64_t end_ns, const std::string& outcome,
                 const std::string& summary_json);
  std::optional<TrialRecord> open_trial();  // the trial without an end, if any
  std::optional<TrialRecord> trial(std::int64_t id);
  std::int64_t last_trial_id();
  void write_metric(std::int64_t trial, const MetricRow& m);
  void note_restart(std::int64_t now_ns);
  void close_session(std::int64_t now_ns);

  // The trial's robot states in reception order (table robot_state: stamp_ns, tip_position_*,
  // f_h_*, in_contact), for the metrics, into `out` (cleared first). `out` keeps its
  // storage: it grows, to exactly the trial's count, only for a trial longer than any
  // it held, so one buffer reused across trials holds the longest trial's samples.
  void robot_samples(std::int64_t trial, std::vector<TrialSample>& out);
  // Rows per topic table and missing samples per table for a trial, as a JSON object
  // {"robot_state": {"rows": N, "missing": M, "gaps": G, "overflow": O, "expected": N + M,
  //  "by_reason": {"writer_lost": {"missing": m, "gaps": g, "estimated": false}, ...},
  //  "seq_restarts": R}, ...}
  // (by_reason only where G > 0; seq_restarts, the stream's numbering started again,
  // only where R > 0).
  std::string trial_summary(std::int64_t trial);
  // The session's gaps per reason, as "G gaps, M samples missing (sequence: ..., writer_lost: ...)"
  // or "no gaps".
  std::string gap_totals();

  const std::vector<TableSchema>& tables() const { return tables_; }

 private:
  Connection db_;
  std::string session_id_;
  std::vector<TableSchema> tables_;
  bool created_ = false;
  std::vector<Statement> insert_;  // per table
  std::optional<Statement> gap_stmt_, seq_stmt_, event_stmt_, metric_stmt_;
};

// Journal mode of an open connection ("wal" expected).
std::string journal_mode(Connection& c);

}  // namespace avf::logger
