#include "avf/logger/session_logger.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace avf::logger {

namespace fs = std::filesystem;

namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch()).count();
}
std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string generated_id() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y%m%d-%H%M%S", &tm);
  return buf;
}

std::string mm(double m) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(3);
  os << m * 1e3 << " mm";
  return os.str();
}

// Writes `text` to `file` so that a crash leaves either the old or the new content.
void write_atomically(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + tmp.string());
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok) throw std::runtime_error("cannot write " + tmp.string());
  fs::rename(tmp, file);
  const int dir = ::open(file.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

}  // namespace

bool valid_session_id(const std::string& id) {
  if (id.empty() || id.size() > 64 || id[0] == '.') return false;
  for (char c : id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  }
  return true;
}

void LoggerOptions::validate() const {
  if (database_dir.empty()) throw std::invalid_argument("database_dir is empty");
  if (queue_capacity < 1000) throw std::invalid_argument("queue_capacity must be >= 1000 rows");
  if (batch_rows < 1 || batch_rows > queue_capacity) throw std::invalid_argument("batch_rows must be in [1, queue_capacity]");
  if (!(batch_period_s >= 0.001 && batch_period_s <= 10.0)) throw std::invalid_argument("batch_period_s must be in [0.001, 10] s");
  metrics.validate();
}

SessionLogger::SessionLogger(LoggerOptions options, std::vector<TableSchema> tables)
    : options_(std::move(options)),
      tables_(std::move(tables)),
      queue_(options_.queue_capacity, tables_.size(), options_.batch_rows),
      tracker_(tables_.size()),
      overflow_seen_(tables_.size(), 0),
      last_warn_ns_(8, 0) {
  options_.validate();
  for (const auto& t : tables_) {
    validate(t);
    // The publisher's stamp (idl/Common.idl), for the rate of a lost writer's outage.
    int stamp = -1;
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      if (t.columns[c].name == "stamp_ns" && t.columns[c].type == ColumnType::kInteger) stamp = static_cast<int>(c);
    }
    stamp_column_.push_back(stamp);
  }
  std::error_code ec;
  fs::create_directories(options_.database_dir, ec);
  if (!fs::is_directory(options_.database_dir)) {
    throw std::runtime_error("cannot create the session directory " + options_.database_dir.string() +
                             (ec ? ": " + ec.message() : ""));
  }
  stats_.per_table.resize(tables_.size());
  stats_.queue_capacity = queue_.capacity();
  // Resume the session of the state file before the writer thread starts.
  if (fs::exists(state_file())) {
    try {
      const auto j = nlohmann::json::parse(std::ifstream(state_file()));
      const auto id = j.at("session_id").get<std::string>();
      if (!valid_session_id(id)) throw std::runtime_error("bad session id '" + id + "'");
      if (!fs::exists(options_.database_dir / (id + ".sqlite"))) {
        throw std::runtime_error("its database " + (options_.database_dir / (id + ".sqlite")).string() + " is missing");
      }
      const auto r = open_session_locked(id, true);
      resume_note_ = r.message;
    } catch (const std::exception& e) {
      resume_note_ = "state file " + state_file().string() + " ignored: " + e.what();
      db_.reset();
      fs::remove(state_file(), ec);
    }
  }
  writer_ = std::thread([this] { writer_loop(); });
}

SessionLogger::~SessionLogger() {
  stop_.store(true);
  queue_.wake();
  if (writer_.joinable()) writer_.join();
}

bool SessionLogger::push(Row&& row) {
  row.trial = current_trial_.load(std::memory_order_relaxed);
  return queue_.push(std::move(row));
}

void SessionLogger::writer_event(std::uint32_t table, std::uint64_t writer, bool matched) {
  Row r;
  r.kind = matched ? RowKind::kWriterMatched : RowKind::kWriterLost;
  r.table = table;
  r.writer = writer;
  r.recv_ns = now_ns();
  push(std::move(r));
}

void SessionLogger::warn(const std::string& code, const std::string& message) {
  if (!options_.warn) return;
  const std::size_t slot = std::hash<std::string>{}(code) % last_warn_ns_.size();
  const auto t = steady_ns();
  if (t - last_warn_ns_[slot] < 1'000'000'000) return;  // throttled: at most 1/s per kind
  last_warn_ns_[slot] = t;
  options_.warn(code, message);
}

void SessionLogger::writer_loop() {
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(options_.batch_period_s * 1e9));
  while (!stop_.load()) {
    queue_.pop_all(batch_, period);
    write_batch(batch_);
    std::deque<std::packaged_task<CommandResult()>> tasks;
    {
      std::lock_guard lock(tasks_mutex_);
      tasks.swap(tasks_);
    }
    for (auto& t : tasks) t();
  }
  // Stop: what is queued goes in, then the tasks still waiting get an answer.
  drain();
  std::lock_guard lock(tasks_mutex_);
  for (auto& t : tasks_) t();
  tasks_.clear();
}

void SessionLogger::drain() {
  queue_.pop_all(batch_, std::chrono::nanoseconds(0));
  write_batch(batch_);
}

void SessionLogger::write_batch(std::vector<Row>& rows) {
  std::vector<std::pair<std::uint32_t, std::uint64_t>> overflow;
  for (std::uint32_t i = 0; i < tables_.size(); ++i) {
    const auto o = queue_.overflow(i);
    if (o != overflow_seen_[i]) {
      overflow.emplace_back(i, o - overflow_seen_[i]);
      overflow_seen_[i] = o;
    }
  }
  if (!overflow.empty()) {
    std::uint64_t n = 0;
    for (auto& [t, c] : overflow) n += c;
    warn("logger_queue_overflow", std::to_string(n) + " rows dropped: the queue of " +
                                      std::to_string(queue_.capacity()) + " rows was full (database too slow?)");
  }
  if (rows.empty() && overflow.empty()) return;
  const std::int64_t t0 = steady_ns();
  // Sequence bookkeeping runs with or without a session: the counters stay meaningful.
  struct Found {
    Gap gap;
    std::int64_t detected_ns;
    std::uint32_t trial;
  };
  std::vector<Found> gaps;
  struct WriterChange {
    std::int64_t stamp_ns;
    bool lost;
    std::uint32_t table;
    std::uint64_t writer;
  };
  std::vector<WriterChange> changes;
  struct Restarted {
    SeqRestart restart;
    std::int64_t recv_ns;
  };
  std::vector<Restarted> restarts;
  std::size_t kept = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    auto& r = rows[k];
    if (r.kind != RowKind::kSample) {  // a writer matched or lost: an event, not a row
      const bool lost = r.kind == RowKind::kWriterLost;
      if (!lost) {
        tracker_.writer_matched(r.table, r.writer, r.recv_ns);
      } else if (auto g = tracker_.writer_lost(r.table, r.writer, r.recv_ns, r.trial)) {
        const std::uint32_t trial = g->trial != 0 ? g->trial : r.trial;
        gaps.push_back({std::move(*g), r.recv_ns, trial});
      }
      changes.push_back({r.recv_ns, lost, r.table, r.writer});
      continue;
    }
    const auto& schema = tables_[r.table];
    if (schema.seq_column >= 0) {
      if (const auto* seq = std::get_if<std::int64_t>(&r.values[static_cast<std::size_t>(schema.seq_column)])) {
        std::int64_t stamp = 0;
        if (const int sc = stamp_column_[r.table]; sc >= 0) {
          if (const auto* v = std::get_if<std::int64_t>(&r.values[static_cast<std::size_t>(sc)])) stamp = *v;
        }
        auto o = tracker_.observe(r.table, r.writer, static_cast<std::uint64_t>(*seq), r.recv_ns, stamp, r.trial);
        if (o.duplicate) continue;  // already stored before a restart
        if (o.seq_restart) restarts.push_back({std::move(*o.seq_restart), r.recv_ns});
        if (o.gap) {
          // A publisher's outage belongs to the trial it began in.
          const std::uint32_t trial = o.gap->reason == GapReason::kWriterLost && o.gap->trial != 0 ? o.gap->trial : r.trial;
          gaps.push_back({std::move(*o.gap), r.recv_ns, trial});
        }
        if (kept != k) rows[kept] = std::move(r);
        ++kept;
        continue;
      }
    }
    tracker_.count(r.table);
    if (schema.latched) latched_last_[{r.table, r.writer}] = r;
    if (kept != k) rows[kept] = std::move(r);
    ++kept;
  }
  rows.resize(kept);
  if (!db_) {
    std::lock_guard lock(status_mutex_);
    stats_.discarded_no_session += rows.size();
    stats_.queue_overflow = queue_.overflow_total();
    stats_.queue_high_water = queue_.high_water();
    stats_.total = tracker_.total();
    for (std::uint32_t i = 0; i < tables_.size(); ++i) stats_.per_table[i] = tracker_.counts(i);
    rows.clear();
    return;
  }
  bool ok = true;
  try {
    db_->begin();
    for (const auto& r : rows) db_->insert_row(r);
    for (const auto& f : gaps) db_->insert_gap(f.gap, f.detected_ns, f.trial);
    for (const auto& c : changes) {
      db_->event(c.stamp_ns, c.lost ? "writer_lost" : "writer_matched", tables_[c.table].name, 0.0,
                 "writer " + std::to_string(c.writer));
    }
    for (const auto& [t, c] : overflow) {
      db_->event(now_ns(), "overflow", tables_[t].name, static_cast<double>(c), "rows dropped: queue full");
    }
    for (const auto& x : restarts) {  // value: the silence before it [s] (0: unknown)
      db_->event(x.recv_ns, "seq_restart", tables_[x.restart.table].name, static_cast<double>(x.restart.silent_ns) * 1e-9,
                 "writer " + std::to_string(x.restart.writer) + ": " + x.restart.detail);
    }
    db_->save_seq_state(tracker_.take_dirty());
    db_->commit();
  } catch (const std::exception& e) {
    ok = false;
    db_->rollback();
    warn("logger_commit_failed", std::string("a batch of ") + std::to_string(rows.size()) + " rows is lost: " + e.what());
  }
  const double commit_ms = static_cast<double>(steady_ns() - t0) * 1e-6;
  std::lock_guard lock(status_mutex_);
  if (ok) {
    stats_.rows_written += rows.size();
    ++stats_.batches;
    stats_.last_batch_rows = rows.size();
    stats_.max_batch_rows = std::max<std::uint64_t>(stats_.max_batch_rows, rows.size());
    stats_.max_commit_ms = std::max(stats_.max_commit_ms, commit_ms);
  } else {
    ++stats_.commit_errors;
    stats_.rows_lost_on_error += rows.size();
  }
  stats_.queue_overflow = queue_.overflow_total();
  stats_.queue_high_water = queue_.high_water();
  stats_.total = tracker_.total();
  for (std::uint32_t i = 0; i < tables_.size(); ++i) stats_.per_table[i] = tracker_.counts(i);
  rows.clear();
}

CommandResult SessionLogger::run_on_writer(std::function<CommandResult()> task) {
  std::packaged_task<CommandResult()> pt([this, t = std::move(task)] {
    try {
      return t();
    } catch (const std::exception& e) {
      if (db_) db_->rollback();  // a command that failed half-way leaves no transaction open
      return CommandResult{false, std::string("failed: ") + e.what()};
    }
  });
  auto future = pt.get_future();
  {
    std::lock_guard lock(tasks_mutex_);
    tasks_.push_back(std::move(pt));
  }
  queue_.wake();
  return future.get();
}

void SessionLogger::write_state_file() {
  const nlohmann::json j{{"session_id", db_->session_id()},
                         {"database", db_->file().filename().string()},
                         {"written_ns", now_ns()}};
  write_atomically(state_file(), j.dump(2) + "\n");
}

CommandResult SessionLogger::open_session_locked(const std::string& id, bool resume) {
  const fs::path file = options_.database_dir / (id + ".sqlite");
  const bool existed = fs::exists(file);
  auto db = std::make_unique<SessionDatabase>(file, id, tables_, now_ns());
  std::string message;
  SessionStatus st;
  st.session_id = id;
  st.database = file;
  if (resume) {
    db->begin();
    db->note_restart(now_ns());
    db->commit();
    const std::int64_t resumed = now_ns();
    for (const auto& s : db->load_seq_state()) tracker_.restore(s.table, s.writer, s.last_seq, resumed);
    message = "resumed session " + id + " (" + file.string() + ")";
  } else {
    message = (existed ? "reopened session " : "opened session ") + id + " (" + file.string() + ")";
    db->begin();
    db->event(now_ns(), existed ? "session_reopen" : "session_open", "", 0, "");
    // The current value of every latched topic (received before the session opened).
    for (const auto& [key, row] : latched_last_) db->insert_row(row);
    db->commit();
  }
  if (auto t = db->open_trial()) {
    st.trial_active = true;
    st.trial_id = static_cast<std::uint32_t>(t->id);
    st.subject = t->subject;
    st.task = t->task;
    st.condition = t->condition;
    st.trial_started_ns = t->start_ns;
    current_trial_.store(st.trial_id);
    message += resume ? ", continuing trial " + std::to_string(t->id) : "; trial " + std::to_string(t->id) + " is still open";
  } else {
    st.trial_id = static_cast<std::uint32_t>(db->last_trial_id());
  }
  db_ = std::move(db);
  write_state_file();
  std::lock_guard lock(status_mutex_);
  status_ = st;
  return {true, message};
}

void SessionLogger::close_session_locked() {
  db_->begin();
  db_->event(now_ns(), "session_close", "", 0, "");
  db_->close_session(now_ns());
  db_->commit();
  // A full checkpoint so that the .sqlite file alone holds the session.
  db_->connection().exec("PRAGMA wal_checkpoint(TRUNCATE)");
  db_.reset();
  std::error_code ec;
  fs::remove(state_file(), ec);
  std::lock_guard lock(status_mutex_);
  status_ = SessionStatus{};
}

CommandResult SessionLogger::start_session(const std::string& requested) {
  const std::string id = requested.empty() ? generated_id() : requested;
  if (!valid_session_id(id)) {
    return {false, "refused: session id '" + id + "' must be 1-64 characters of A-Z a-z 0-9 _ - . (not starting with '.')"};
  }
  return run_on_writer([this, id] {
    if (db_) return CommandResult{false, "refused: session " + db_->session_id() + " is open: stop it first (vfctl session stop)"};
    drain();  // rows before the session are not part of it
    return open_session_locked(id, false);
  });
}

CommandResult SessionLogger::stop_session() {
  return run_on_writer([this] {
    if (!db_) return CommandResult{false, "refused: no session is open"};
    if (current_trial() != 0) {
      return CommandResult{false, "refused: trial " + std::to_string(current_trial()) +
                                      " is running: stop it first (vfctl trial stop)"};
    }
    drain();
    const auto id = db_->session_id();
    const auto file = db_->file();
    const auto gaps = db_->gap_totals();
    close_session_locked();
    return CommandResult{true, "closed session " + id + " (" + file.string() + "); " + gaps};
  });
}

CommandResult SessionLogger::start_trial(const TrialRequest& r) {
  if (r.subject.empty() || r.subject.size() > 64) return {false, "refused: subject must be 1-64 characters"};
  if (r.task < 1 || r.task > 3) return {false, "refused: task must be 1, 2 or 3 (got " + std::to_string(r.task) + ")"};
  if (r.condition != "free" && r.condition != "vf") {
    return {false, "refused: condition must be 'free' or 'vf' (got '" + r.condition + "')"};
  }
  return run_on_writer([this, r] {
    std::string prefix;
    if (!db_) {
      if (!options_.auto_open_session) return CommandResult{false, "refused: no session is open (vfctl session start)"};
      const auto opened = open_session_locked(generated_id(), false);
      if (!opened.ok) return opened;
      prefix = opened.message + "; ";
    }
    if (current_trial() != 0) {
      std::lock_guard lock(status_mutex_);
      return CommandResult{false, "refused: trial " + std::to_string(status_.trial_id) + " (subject " + status_.subject +
                                      ", task " + std::to_string(status_.task) + ", " + status_.condition +
                                      ") is running: stop it first (vfctl trial stop)"};
    }
    drain();  // rows before the start are not the trial's
    TrialRecord t;
    t.subject = r.subject;
    t.task = r.task;
    t.condition = r.condition;
    t.start_ns = now_ns();
    db_->begin();
    const auto id = db_->start_trial(t);
    db_->event(t.start_ns, "trial_start", "", static_cast<double>(id), r.subject);
    db_->commit();
    {
      std::lock_guard lock(status_mutex_);
      status_.trial_active = true;
      status_.trial_id = static_cast<std::uint32_t>(id);
      status_.subject = r.subject;
      status_.task = r.task;
      status_.condition = r.condition;
      status_.trial_started_ns = t.start_ns;
    }
    current_trial_.store(static_cast<std::uint32_t>(id));
    return CommandResult{true, prefix + "trial " + std::to_string(id) + " started: subject " + r.subject + ", task " +
                                   std::to_string(r.task) + ", " + r.condition + " (session " + db_->session_id() + ")"};
  });
}

CommandResult SessionLogger::stop_trial(const std::string& outcome_in, const ReferenceProvider& reference,
                                        const std::string& abort_reason) {
  const std::string outcome = outcome_in.empty() ? "completed" : outcome_in;
  if (outcome != "completed" && outcome != "aborted") {
    return {false, "refused: outcome must be 'completed' or 'aborted' (got '" + outcome + "')"};
  }
  const auto st = status();
  if (!st.trial_active) return {false, "refused: no trial is running"};
  // The reference is prepared here, on the control thread (it may read files).
  std::string why;
  std::optional<MetricsReference> ref;
  if (reference) ref = reference(st.task, why);
  // From here on rows are no longer the trial's.
  current_trial_.store(0);
  return run_on_writer([this, outcome, st, ref = std::move(ref), why, abort_reason] {
    if (!db_) return CommandResult{false, "refused: no session is open"};
    drain();
    const std::int64_t id = st.trial_id;
    const auto end = now_ns();
    std::string message = "trial " + std::to_string(id) + " stopped (" + outcome + (abort_reason.empty() ? "" : ": " + abort_reason) + ")";
    std::optional<TrialMetrics> metrics;
    std::string metrics_error;
    if (ref) {
      try {
        db_->robot_samples(id, trial_samples_);
        metrics = compute_trial_metrics(trial_samples_, *ref, options_.metrics, metrics_scratch_);
      } catch (const std::exception& e) {
        metrics_error = e.what();
      }
    } else {
      metrics_error = "no reference path: " + why;
    }
    db_->begin();
    // Publishers lost during the trial that nobody replaced: their outage up to the stop.
    for (const auto& g : tracker_.close_outages(end, "the trial stop", st.trial_started_ns)) db_->insert_gap(g, end, st.trial_id);
    auto summary = nlohmann::json::parse(db_->trial_summary(id));
    nlohmann::json s{{"topics", summary}};
    if (ref) s["reference"] = ref->source;
    if (!metrics_error.empty()) s["metrics_error"] = metrics_error;
    if (!abort_reason.empty()) s["abort_reason"] = abort_reason;
    db_->end_trial(id, end, outcome, s.dump());
    if (metrics) {
      for (const auto& row : metrics->rows()) db_->write_metric(id, row);
    }
    db_->event(end, "trial_stop", "", static_cast<double>(id), abort_reason.empty() ? outcome : outcome + ": " + abort_reason);
    db_->commit();
    {
      std::lock_guard lock(status_mutex_);
      status_.trial_active = false;
      status_.subject.clear();
      status_.task = 0;
      status_.condition.clear();
      status_.trial_started_ns = 0;
      last_metrics_ = metrics;
      stats_.trial_buffer_bytes = trial_samples_.capacity() * sizeof(TrialSample) +
                                  metrics_scratch_.tracking.capacity() * sizeof(double);
    }
    if (metrics) {
      if (metrics->tracking_error.count > 0) {
        message += "; tracking error mean " + mm(metrics->tracking_error.mean) + ", median " +
                   mm(metrics->tracking_error.median) + ", IQR " + mm(metrics->tracking_error.iqr) + ", max " +
                   mm(metrics->tracking_error.max) + " over " + std::to_string(metrics->tracking_error.count) + " contact samples";
      } else {
        message += "; no contact samples";
      }
      if (!metrics->marks.empty()) {
        message += "; " + std::to_string(metrics->marks.size()) + " marks, mean |x_b| " + mm(metrics->target_error_b_abs.mean);
      }
    } else {
      message += "; metrics not computed: " + metrics_error;
    }
    if (summary.contains("robot_state")) {
      const auto& rs = summary["robot_state"];
      message += "; robot_state " + std::to_string(rs["rows"].get<std::int64_t>()) + " rows, " +
                 std::to_string(rs["missing"].get<std::int64_t>()) + " missing";
    }
    // Every topic that missed samples, and why (the outages of publishers included).
    std::string gaps;
    for (const auto& [table, e] : summary.items()) {
      if (!e.contains("by_reason")) continue;
      std::string reasons;
      for (const auto& [reason, r] : e["by_reason"].items()) {
        reasons += (reasons.empty() ? "" : ", ") + reason + (r["estimated"].get<bool>() ? " (estimated)" : "");
      }
      gaps += (gaps.empty() ? "" : ", ") + table + " " + std::to_string(e["missing"].get<std::int64_t>()) + " in " +
              std::to_string(e["gaps"].get<std::int64_t>()) + " (" + reasons + ")";
    }
    if (!gaps.empty()) message += "; gaps: " + gaps;
    // Streams whose numbering started again (a restart upstream: docs/logger.md).
    std::string restarted;
    for (const auto& [table, e] : summary.items()) {
      if (e.contains("seq_restarts")) {
        restarted += (restarted.empty() ? "" : ", ") + table + " " + std::to_string(e["seq_restarts"].get<std::int64_t>());
      }
    }
    if (!restarted.empty()) message += "; seq started again: " + restarted;
    return CommandResult{true, message};
  });
}

void SessionLogger::flush() {
  run_on_writer([this] {
    drain();
    return CommandResult{true, ""};
  });
}

SessionStatus SessionLogger::status() const {
  std::lock_guard lock(status_mutex_);
  return status_;
}

WriterStats SessionLogger::stats() const {
  std::lock_guard lock(status_mutex_);
  return stats_;
}

std::optional<TrialMetrics> SessionLogger::last_metrics() const {
  std::lock_guard lock(status_mutex_);
  return last_metrics_;
}

}  // namespace avf::logger
