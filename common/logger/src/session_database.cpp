#include "avf/logger/session_database.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>

namespace avf::logger {

namespace {

const char* kFixedSchema = R"sql(
CREATE TABLE IF NOT EXISTS sessions (
  id TEXT PRIMARY KEY, created_ns INTEGER NOT NULL, closed_ns INTEGER,
  host TEXT, schema_version INTEGER NOT NULL, restarts INTEGER NOT NULL DEFAULT 0);
CREATE TABLE IF NOT EXISTS trials (
  id INTEGER PRIMARY KEY, session TEXT NOT NULL, subject TEXT NOT NULL, task INTEGER NOT NULL,
  condition TEXT NOT NULL, start_ns INTEGER NOT NULL, end_ns INTEGER, outcome TEXT,
  summary TEXT);
CREATE TABLE IF NOT EXISTS metrics (
  id INTEGER PRIMARY KEY, trial INTEGER NOT NULL REFERENCES trials(id), name TEXT NOT NULL,
  value REAL NOT NULL, unit TEXT NOT NULL, UNIQUE (trial, name));
CREATE TABLE IF NOT EXISTS gaps (
  id INTEGER PRIMARY KEY, topic TEXT NOT NULL, table_name TEXT NOT NULL, writer INTEGER NOT NULL,
  from_seq INTEGER NOT NULL, to_seq INTEGER NOT NULL, count INTEGER NOT NULL,
  detected_ns INTEGER NOT NULL, trial INTEGER, reason TEXT NOT NULL, estimated INTEGER NOT NULL DEFAULT 0,
  detail TEXT);
CREATE TABLE IF NOT EXISTS seq_state (
  table_name TEXT NOT NULL, writer INTEGER NOT NULL, last_seq INTEGER NOT NULL,
  PRIMARY KEY (table_name, writer));
CREATE TABLE IF NOT EXISTS events (
  id INTEGER PRIMARY KEY, stamp_ns INTEGER NOT NULL, kind TEXT NOT NULL, table_name TEXT,
  value REAL, detail TEXT);
)sql";

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

}  // namespace

std::string journal_mode(Connection& c) { return c.scalar_text("PRAGMA journal_mode"); }

SessionDatabase::SessionDatabase(const std::filesystem::path& file, const std::string& session_id,
                                 const std::vector<TableSchema>& tables, std::int64_t now_ns)
    : db_(file, Connection::Mode::kCreate), session_id_(session_id), tables_(tables) {
  // WAL: readers (vfctl export, sqlite3) never block the writer; synchronous=NORMAL: a
  // commit is durable against a process crash (SIGKILL), an OS crash may lose the last
  // transactions but never corrupts the file.
  if (journal_mode(db_) != "wal") {
    const auto mode = db_.scalar_text("PRAGMA journal_mode=WAL");
    if (mode != "wal") throw SqliteError(file.string() + ": cannot switch to WAL (journal_mode " + mode + ")", 0);
  }
  db_.exec("PRAGMA synchronous=NORMAL");
  db_.exec("PRAGMA foreign_keys=ON");
  db_.exec("BEGIN");
  db_.exec(kFixedSchema);
  // A database of an older logger (schema 1) lacks the gaps' estimated and detail columns.
  if (db_.scalar_int("SELECT COUNT(*) FROM pragma_table_info('gaps') WHERE name = 'detail'") == 0) {
    db_.exec("ALTER TABLE gaps ADD COLUMN estimated INTEGER NOT NULL DEFAULT 0");
    db_.exec("ALTER TABLE gaps ADD COLUMN detail TEXT");
  }
  for (const auto& t : tables_) {
    validate(t);
    std::string sql = "CREATE TABLE IF NOT EXISTS " + quote_identifier(t.name) +
                      " (id INTEGER PRIMARY KEY, recv_ns INTEGER NOT NULL, trial INTEGER, writer INTEGER NOT NULL";
    for (const auto& c : t.columns) sql += ", " + quote_identifier(c.name) + " " + sql_type(c.type);
    sql += ")";
    db_.exec(sql);
    db_.exec("CREATE INDEX IF NOT EXISTS " + quote_identifier(t.name + "_trial") + " ON " +
             quote_identifier(t.name) + " (trial)");
  }
  {
    Statement st(db_, "SELECT COUNT(*) FROM sessions WHERE id = ?");
    st.bind(1, std::string_view(session_id_));
    st.step();
    created_ = st.integer(0) == 0;
  }
  if (created_) {
    Statement st(db_, "INSERT INTO sessions (id, created_ns, host, schema_version) VALUES (?, ?, ?, ?)");
    st.bind(1, std::string_view(session_id_));
    st.bind(2, now_ns);
    st.bind(3, std::string_view(host_name()));
    st.bind(4, static_cast<std::int64_t>(kSchemaVersion));
    st.step();
  }
  db_.exec("COMMIT");

  for (const auto& t : tables_) {
    std::string sql = "INSERT INTO " + quote_identifier(t.name) + " (recv_ns, trial, writer";
    std::string params = "?, ?, ?";
    for (const auto& c : t.columns) {
      sql += ", " + quote_identifier(c.name);
      params += ", ?";
    }
    insert_.emplace_back(db_, sql + ") VALUES (" + params + ")");
  }
  gap_stmt_.emplace(db_, "INSERT INTO gaps (topic, table_name, writer, from_seq, to_seq, count, detected_ns, trial, reason, estimated, detail) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  seq_stmt_.emplace(db_, "INSERT INTO seq_state (table_name, writer, last_seq) VALUES (?, ?, ?) ON CONFLICT (table_name, writer) DO UPDATE SET last_seq = excluded.last_seq");
  event_stmt_.emplace(db_, "INSERT INTO events (stamp_ns, kind, table_name, value, detail) VALUES (?, ?, ?, ?, ?)");
  metric_stmt_.emplace(db_, "INSERT INTO metrics (trial, name, value, unit) VALUES (?, ?, ?, ?) ON CONFLICT (trial, name) DO UPDATE SET value = excluded.value, unit = excluded.unit");
}

void SessionDatabase::rollback() {
  try {
    db_.exec("ROLLBACK");
  } catch (const SqliteError&) {
    // No transaction open (SQLite rolled it back itself): nothing to undo.
  }
}

void SessionDatabase::insert_row(const Row& row) {
  auto& st = insert_.at(row.table);
  st.bind(1, row.recv_ns);
  if (row.trial != 0) st.bind(2, static_cast<std::int64_t>(row.trial));
  else st.bind_null(2);
  st.bind(3, static_cast<std::int64_t>(row.writer));
  for (std::size_t i = 0; i < row.values.size(); ++i) st.bind(static_cast<int>(i) + 4, row.values[i]);
  st.step();
  st.reset();
}

void SessionDatabase::insert_gap(const Gap& g, std::int64_t detected_ns, std::uint32_t trial) {
  auto& st = *gap_stmt_;
  const auto& t = tables_.at(g.table);
  st.bind(1, std::string_view(t.topic));
  st.bind(2, std::string_view(t.name));
  st.bind(3, static_cast<std::int64_t>(g.writer));
  st.bind(4, static_cast<std::int64_t>(g.from_seq));
  st.bind(5, static_cast<std::int64_t>(g.to_seq));
  st.bind(6, static_cast<std::int64_t>(g.count));
  st.bind(7, detected_ns);
  if (trial != 0) st.bind(8, static_cast<std::int64_t>(trial));
  else st.bind_null(8);
  st.bind(9, std::string_view(to_string(g.reason)));
  st.bind(10, std::int64_t{g.estimated ? 1 : 0});
  if (g.detail.empty()) st.bind_null(11);
  else st.bind(11, std::string_view(g.detail));
  st.step();
  st.reset();
}

void SessionDatabase::save_seq_state(const std::vector<SequenceTracker::StreamState>& streams) {
  auto& st = *seq_stmt_;
  for (const auto& s : streams) {
    st.bind(1, std::string_view(tables_.at(s.table).name));
    st.bind(2, static_cast<std::int64_t>(s.writer));
    st.bind(3, static_cast<std::int64_t>(s.last_seq));
    st.step();
    st.reset();
  }
}

std::vector<SequenceTracker::StreamState> SessionDatabase::load_seq_state() {
  std::vector<SequenceTracker::StreamState> out;
  Statement st(db_, "SELECT table_name, writer, last_seq FROM seq_state");
  while (st.step()) {
    const auto name = st.text(0);
    for (std::size_t i = 0; i < tables_.size(); ++i) {
      if (tables_[i].name == name) {
        out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint64_t>(st.integer(1)),
                       static_cast<std::uint64_t>(st.integer(2))});
      }
    }
  }
  return out;
}

void SessionDatabase::event(std::int64_t stamp_ns, const std::string& kind, const std::string& table,
                            double value, const std::string& detail) {
  auto& st = *event_stmt_;
  st.bind(1, stamp_ns);
  st.bind(2, std::string_view(kind));
  if (table.empty()) st.bind_null(3);
  else st.bind(3, std::string_view(table));
  st.bind(4, value);
  st.bind(5, std::string_view(detail));
  st.step();
  st.reset();
}

std::int64_t SessionDatabase::start_trial(const TrialRecord& t) {
  Statement st(db_, "INSERT INTO trials (session, subject, task, condition, start_ns) VALUES (?, ?, ?, ?, ?)");
  st.bind(1, std::string_view(session_id_));
  st.bind(2, std::string_view(t.subject));
  st.bind(3, static_cast<std::int64_t>(t.task));
  st.bind(4, std::string_view(t.condition));
  st.bind(5, t.start_ns);
  st.step();
  return db_.last_insert_rowid();
}

void SessionDatabase::end_trial(std::int64_t id, std::int64_t end_ns, const std::string& outcome,
                                const std::string& summary_json) {
  Statement st(db_, "UPDATE trials SET end_ns = ?, outcome = ?, summary = ? WHERE id = ?");
  st.bind(1, end_ns);
  st.bind(2, std::string_view(outcome));
  st.bind(3, std::string_view(summary_json));
  st.bind(4, id);
  st.step();
}

namespace {
TrialRecord read_trial(Statement& st) {
  TrialRecord t;
  t.id = st.integer(0);
  t.session = st.text(1);
  t.subject = st.text(2);
  t.task = static_cast<int>(st.integer(3));
  t.condition = st.text(4);
  t.start_ns = st.integer(5);
  if (!st.is_null(6)) t.end_ns = st.integer(6);
  t.outcome = st.text(7);
  return t;
}
}  // namespace

std::optional<TrialRecord> SessionDatabase::open_trial() {
  Statement st(db_, "SELECT id, session, subject, task, condition, start_ns, end_ns, outcome FROM trials WHERE end_ns IS NULL ORDER BY id DESC LIMIT 1");
  if (!st.step()) return std::nullopt;
  return read_trial(st);
}

std::optional<TrialRecord> SessionDatabase::trial(std::int64_t id) {
  Statement st(db_, "SELECT id, session, subject, task, condition, start_ns, end_ns, outcome FROM trials WHERE id = ?");
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return read_trial(st);
}

std::int64_t SessionDatabase::last_trial_id() { return db_.scalar_int("SELECT COALESCE(MAX(id), 0) FROM trials"); }

void SessionDatabase::write_metric(std::int64_t trial, const MetricRow& m) {
  auto& st = *metric_stmt_;
  st.bind(1, trial);
  st.bind(2, std::string_view(m.name));
  st.bind(3, m.value);
  st.bind(4, std::string_view(m.unit));
  st.step();
  st.reset();
}

void SessionDatabase::note_restart(std::int64_t now_ns) {
  Statement st(db_, "UPDATE sessions SET restarts = restarts + 1 WHERE id = ?");
  st.bind(1, std::string_view(session_id_));
  st.step();
  event(now_ns, "resume", "", 0, "logger restarted during the session: reopened");
}

void SessionDatabase::close_session(std::int64_t now_ns) {
  Statement st(db_, "UPDATE sessions SET closed_ns = ? WHERE id = ?");
  st.bind(1, now_ns);
  st.bind(2, std::string_view(session_id_));
  st.step();
}

void SessionDatabase::robot_samples(std::int64_t trial, std::vector<TrialSample>& out) {
  out.clear();
  bool has_table = false;
  for (const auto& t : tables_) has_table |= t.name == "robot_state";
  if (!has_table) return;
  {
    // Sized once: push_back's doubling would leave up to twice the trial behind.
    Statement n(db_, "SELECT COUNT(*) FROM robot_state WHERE trial = ?");
    n.bind(1, trial);
    n.step();
    out.reserve(static_cast<std::size_t>(n.integer(0)));
  }
  Statement st(db_, "SELECT stamp_ns, tip_position_0, tip_position_1, tip_position_2, f_h_0, f_h_1, f_h_2, in_contact, "
                    "contact_force FROM robot_state WHERE trial = ? ORDER BY id");
  st.bind(1, trial);
  while (st.step()) {
    TrialSample s;
    s.t = static_cast<double>(st.integer(0)) * 1e-9;
    s.p_tip = {st.real(1), st.real(2), st.real(3)};
    s.f_h = {st.real(4), st.real(5), st.real(6)};
    s.in_contact = st.integer(7) != 0;
    s.contact_force = st.real(8);
    out.push_back(s);
  }
}

std::string SessionDatabase::trial_summary(std::int64_t trial) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& t : tables_) {
    Statement rows(db_, "SELECT COUNT(*) FROM " + quote_identifier(t.name) + " WHERE trial = ?");
    rows.bind(1, trial);
    rows.step();
    Statement gaps(db_, "SELECT COALESCE(SUM(count), 0), COUNT(*) FROM gaps WHERE table_name = ? AND trial = ?");
    gaps.bind(1, std::string_view(t.name));
    gaps.bind(2, trial);
    gaps.step();
    Statement over(db_, "SELECT COALESCE(SUM(value), 0) FROM events WHERE kind = 'overflow' AND table_name = ? AND stamp_ns >= (SELECT start_ns FROM trials WHERE id = ?)");
    over.bind(1, std::string_view(t.name));
    over.bind(2, trial);
    over.step();
    nlohmann::json e{{"rows", rows.integer(0)}, {"missing", gaps.integer(0)}, {"gaps", gaps.integer(1)},
                     {"overflow", static_cast<std::int64_t>(over.real(0))}};
    if (t.seq_column >= 0) e["expected"] = rows.integer(0) + gaps.integer(0);
    if (gaps.integer(1) > 0) {
      // What the missing samples are: lost in transit, the logger's own restart, or the
      // outage of a publisher (docs/logger.md).
      Statement why(db_, "SELECT reason, SUM(count), COUNT(*), MAX(estimated) FROM gaps WHERE table_name = ? AND trial = ? GROUP BY reason ORDER BY reason");
      why.bind(1, std::string_view(t.name));
      why.bind(2, trial);
      nlohmann::json by = nlohmann::json::object();
      while (why.step()) {
        by[why.text(0)] = {{"missing", why.integer(1)}, {"gaps", why.integer(2)}, {"estimated", why.integer(3) != 0}};
      }
      e["by_reason"] = by;
    }
    // Streams whose numbering started again during the trial (the events since its start).
    Statement restarts(db_, "SELECT COUNT(*) FROM events WHERE kind = 'seq_restart' AND table_name = ? AND stamp_ns >= (SELECT start_ns FROM trials WHERE id = ?)");
    restarts.bind(1, std::string_view(t.name));
    restarts.bind(2, trial);
    restarts.step();
    if (restarts.integer(0) > 0) e["seq_restarts"] = restarts.integer(0);
    j[t.name] = e;
  }
  return j.dump();
}

std::string SessionDatabase::gap_totals() {
  Statement st(db_, "SELECT reason, COUNT(*), SUM(count) FROM gaps GROUP BY reason ORDER BY reason");
  std::int64_t gaps = 0, missing = 0;
  std::string parts;
  while (st.step()) {
    gaps += st.integer(1);
    missing += st.integer(2);
    parts += (parts.empty() ? "" : ", ") + st.text(0) + ": " + std::to_string(st.integer(1)) + " gaps, " +
             std::to_string(st.integer(2)) + " samples";
  }
  if (gaps == 0) return "no gaps";
  return std::to_string(gaps) + " gaps, " + std::to_string(missing) + " samples missing (" + parts + ")";
}

}  // namespace avf::logger
