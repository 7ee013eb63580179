// The experiment-logger's core: sessions and trials over a SessionDatabase, fed by a
// bounded RecordQueue and committed by one writer thread in batches.
//
//   DDS listener threads --push(Row)--> RecordQueue --writer thread--> SQLite (WAL)
//
// push() never waits on the database: it takes the queue's short lock, tags the row with
// the open trial and returns (false and counted if the queue is full). The writer thread
// wakes every batch_period_s or as soon as batch_rows rows are queued, and commits
// everything queued in one transaction, together with the gaps the sequence numbers
// reveal and the last seq per stream (seq_state), so the database is consistent at every
// commit. Writers matched and lost travel the same queue (writer_event), so a lost
// writer's last samples are counted before its loss. Session and trial commands run on the writer thread too (one connection, one
// thread), called from one control thread at a time.
//
// Restart safety: the open session is named by <database_dir>/current_session.json,
// written atomically (temporary file, fsync, rename) when a session opens and removed
// when it closes. A logger started while that file exists reopens the database,
// restores seq_state (the first sample of each stream then reports the outage as a gap
// with reason "restart") and continues the open trial (trials.end_ns IS NULL).
// Latched tables: the newest row per writer is kept in memory and written into a session
// when it opens, so a session started after the path was published still records it.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "avf/logger/metrics.hpp"
#include "avf/logger/record_queue.hpp"
#include "avf/logger/schema.hpp"
#include "avf/logger/sequence_tracker.hpp"
#include "avf/logger/session_database.hpp"

namespace avf::logger {

struct LoggerOptions {
  std::filesystem::path database_dir;   // created if missing
  std::size_t queue_capacity = 200'000; // rows (about 3 min of the three 1 kHz streams)
  std::size_t batch_rows = 2'000;       // a commit as soon as this many rows wait
  double batch_period_s = 0.1;          // and at least this often
  bool auto_open_session = true;        // a trial start without a session opens one
  MetricsOptions metrics;
  // Warnings for a person (queue overflow, commit failures); called from the writer
  // thread, throttled to one per second per kind. May be empty.
  std::function<void(const std::string& code, const std::string& message)> warn;
  void validate() const;                // throws std::invalid_argument naming the option
};

struct TrialRequest {
  std::string subject;
  int task = 0;             // 1, 2, 3
  std::string condition;    // "free" | "vf"
};

struct CommandResult {
  bool ok = false;
  std::string message;
};

struct SessionStatus {
  std::string session_id;   // "" when none
  std::filesystem::path database;
  bool trial_active = false;
  std::uint32_t trial_id = 0;
  std::string subject;
  int task = 0;
  std::string condition;
  std::int64_t trial_started_ns = 0;
};

struct WriterStats {
  std::uint64_t rows_written = 0;
  std::uint64_t batches = 0;
  std::uint64_t last_batch_rows = 0;
  std::uint64_t max_batch_rows = 0;
  double max_commit_ms = 0;          // longest batch transaction
  std::uint64_t commit_errors = 0;   // failed transactions (their rows are lost, counted)
  std::uint64_t rows_lost_on_error = 0;
  std::uint64_t discarded_no_session = 0;  // rows received while no session was open
  std::uint64_t queue_overflow = 0;
  std::size_t queue_high_water = 0;
  std::size_t queue_capacity = 0;
  // Storage the trial stop keeps for the metrics (the samples and the tracking errors of
  // the longest trial so far; docs/logger.md, "Memory of the trial stop").
  std::size_t trial_buffer_bytes = 0;
  StreamCounts total;
  std::vector<StreamCounts> per_table;
};

// Returns the reference for metrics of a trial of `task`, or nullopt with the reason in `why`.
using ReferenceProvider = std::function<std::optional<MetricsReference>(int task, std::string& why)>;

class SessionLogger {
 public:
  // Resumes the session named by the state file, if any (resume_note() says what happened).
  // Throws std::invalid_argument for bad options, std::runtime_error if the directory
  // cannot be created.
  SessionLogger(LoggerOptions options, std::vector<TableSchema> tables);
  ~SessionLogger();  // commits what is queued, then stops the writer thread
  SessionLogger(const SessionLogger&) = delete;
  SessionLogger& operator=(const SessionLogger&) = delete;

  // Any thread. Tags the row with the open trial; false: queue full (dropped, counted).
  bool push(Row&& row);
  // Any thread (a reader's listener): a writer of `table`'s topic matched or was lost,
  // now. Queued behind the samples already pushed, never dropped; a lost writer's outage
  // becomes a gap (reason writer_lost) once a writer takes over or the trial stops, and
  // both are events (writer_matched, writer_lost).
  void writer_event(std::uint32_t table, std::uint64_t writer, bool matched);
  std::uint32_t current_trial() const { return current_trial_.load(std::memory_order_relaxed); }

  // Control: one thread at a time. Each answers with a sentence a person reads.
  CommandResult start_session(const std::string& id);  // "" : generated from the UTC time
  CommandResult stop_session();
  CommandResult start_trial(const TrialRequest& request);
  // `reason` (an abort's): in the trial's summary as abort_reason and in its trial_stop event.
  CommandResult stop_trial(const std::string& outcome, const ReferenceProvider& reference,
                           const std::string& abort_reason = "");

  // Blocks until everything pushed before the call is committed.
  void flush();

  SessionStatus status() const;
  WriterStats stats() const;
  const std::string& resume_note() const { return resume_note_; }
  const std::vector<TableSchema>& tables() const { return tables_; }
  std::filesystem::path state_file() const { return options_.database_dir / "current_session.json"; }

  // The metrics of the last trial stopped (for tests and the reply).
  std::optional<TrialMetrics> last_metrics() const;

 private:
  CommandResult run_on_writer(std::function<CommandResult()> task);
  void writer_loop();
  void drain();
  void write_batch(std::vector<Row>& rows);
  CommandResult open_session_locked(const std::string& id, bool resume);
  void close_session_locked();
  void write_state_file();
  void warn(const std::string& code, const std::string& message);

  LoggerOptions options_;
  std::vector<TableSchema> tables_;
  std::vector<int> stamp_column_;  // per table: index of an INTEGER stamp_ns column, -1: none
  RecordQueue queue_;
  std::atomic<std::uint32_t> current_trial_{0};

  // Writer-thread state.
  std::unique_ptr<SessionDatabase> db_;
  SequenceTracker tracker_;
  std::vector<std::uint64_t> overflow_seen_;
  std::vector<Row> batch_;
  std::vector<std::int64_t> last_warn_ns_;
  std::map<std::pair<std::uint32_t, std::uint64_t>, Row> latched_last_;  // latched tables: newest per writer
  // The trial stop's metrics input and scratch, reused trial after trial: the memory of
  // the longest trial, held, instead of a new allocation per stop that malloc keeps.
  std::vector<TrialSample> trial_samples_;
  MetricsScratch metrics_scratch_;

  mutable std::mutex status_mutex_;
  SessionStatus status_;
  WriterStats stats_;
  std::optional<TrialMetrics> last_metrics_;

  std::mutex tasks_mutex_;
  std::deque<std::packaged_task<CommandResult()>> tasks_;
  std::atomic<bool> stop_{false};
  std::string resume_note_;
  std::thread writer_;
};

// A session id is 1-64 characters of [A-Za-z0-9_.-], not starting with '.'.
bool valid_session_id(const std::string& id);

}  // namespace avf::logger
