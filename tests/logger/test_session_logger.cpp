// The batch writer, sessions, trials, restart and latched carry-over (session_logger.hpp,
// session_database.hpp).
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <map>
#include <set>

#include "avf/logger/session_logger.hpp"
#include "logger_test_util.hpp"

namespace avf::logger {
namespace {

using namespace test;

TEST(SessionLogger, RowsInEqualRowsOutInBatchesWithWal) {
  ScratchDir d;
  constexpr int kRows = 20'000;
  std::filesystem::path db;
  {
    SessionLogger log(options(d), test_tables());
    ASSERT_TRUE(log.start_session("unit").ok);
    db = log.status().database;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kRows; ++i) {
      ASSERT_TRUE(log.push(robot_row(i)));
      if (i % 10 == 0) log.push(Row{1, i, 7, 0, {std::string("robot-driver"), std::int64_t{i}}});
    }
    log.flush();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto st = log.stats();
    std::cout << "[ measure  ] " << st.rows_written << " rows in " << s << " s: " << st.rows_written / s
              << " rows/s, " << st.batches << " batches, largest " << st.max_batch_rows << " rows, longest commit "
              << st.max_commit_ms << " ms, queue high water " << st.queue_high_water << "\n";
    EXPECT_EQ(st.rows_written, kRows + kRows / 10u);
    EXPECT_EQ(st.queue_overflow, 0u);
    EXPECT_GT(st.batches, 1u);  // batched, not one transaction per row nor one for all
    EXPECT_LT(st.batches, static_cast<std::uint64_t>(kRows) / 10);
    EXPECT_EQ(st.per_table[0].received, static_cast<std::uint64_t>(kRows));
    EXPECT_EQ(st.per_table[0].missing, 0u);
    // The 1 kHz streams need ~3 300 rows/s; the writer must keep up with margin.
    EXPECT_GT(st.rows_written / s, 10'000.0);
    Connection c(db, Connection::Mode::kReadOnly);
    EXPECT_EQ(journal_mode(c), "wal");
    EXPECT_EQ(c.scalar_int("SELECT COUNT(*) FROM robot_state"), kRows);
    EXPECT_EQ(c.scalar_int("SELECT COUNT(*) FROM heartbeat"), kRows / 10);
    EXPECT_EQ(c.scalar_int("SELECT MAX(seq) - MIN(seq) + 1 FROM robot_state"), kRows);
    EXPECT_EQ(c.scalar_int("SELECT COUNT(*) FROM gaps"), 0);
    EXPECT_EQ(c.scalar_text("SELECT note FROM robot_state LIMIT 1"), "a,b \"q\"");
    EXPECT_EQ(c.scalar_int("SELECT writer FROM heartbeat LIMIT 1"), 7);
    EXPECT_EQ(c.scalar_int("SELECT COUNT(*) FROM robot_state WHERE trial IS NOT NULL"), 0);
  }
  // synchronous=NORMAL is a per-connection setting: check it on a fresh writer connection.
  SessionDatabase again(db, "unit", test_tables(), 0);
  EXPECT_EQ(again.connection().scalar_int("PRAGMA synchronous"), 1);
  EXPECT_FALSE(again.created());
}

// RobotState is 70 columns wide: the rate the writer sustains for rows of that width.
TEST(SessionLogger, WideRowsThroughput) {
  ScratchDir d;
  TableSchema wide{"robot_state", "avf/robot_state", {{"seq", ColumnType::kInteger}}, 0};
  for (int i = 0; i < 69; ++i) wide.columns.push_back({"c_" + std::to_string(i), ColumnType::kReal});
  constexpr int kRows = 60'000;
  SessionLogger log(options(d), {wide});
  ASSERT_TRUE(log.start_session("wide").ok);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kRows; ++i) {
    Row r{0, i, 1, 0, {}};
    r.values.reserve(70);
    r.values.emplace_back(std::int64_t{i});
    for (int c = 0; c < 69; ++c) r.values.emplace_back(i * 1e-3 + c);
    ASSERT_TRUE(log.push(std::move(r)));
  }
  log.flush();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto st = log.stats();
  std::cout << "[ measure  ] 70-column rows: " << kRows / s << " rows/s (" << st.batches << " batches, largest "
            << st.max_batch_rows << ", longest commit " << st.max_commit_ms << " ms)\n";
  EXPECT_EQ(st.rows_written, static_cast<std::uint64_t>(kRows));
  EXPECT_GT(kRows / s, 10'000.0);  // three 1 kHz streams need 3 000 rows/s
}

TEST(SessionLogger, GapsAndOverflowAccountForEverySample) {
  ScratchDir d;
  auto o = options(d);
  o.queue_capacity = 1000;
  o.batch_rows = 1000;
  o.batch_period_s = 5.0;  // the writer wakes only when the queue is full: overflow likely
  std::uint64_t pushed = 0, accepted = 0;
  std::filesystem::path db;
  {
    SessionLogger log(o, test_tables());
    ASSERT_TRUE(log.start_session("gaps").ok);
    db = log.status().database;
    for (int i = 0; i < 20'000; ++i) {
      if (i >= 5000 && i < 5100) continue;  // a real gap of 100 samples
      ++pushed;
      accepted += log.push(robot_row(i));
    }
    log.flush();
    // The last one into an empty queue, so every loss is followed by a received sample.
    ASSERT_TRUE(log.push(robot_row(20'000)));
    ++pushed;
    ++accepted;
    log.flush();
    const auto st = log.stats();
    std::cout << "[ measure  ] overflow " << st.queue_overflow << " of " << pushed << " rows\n";
    EXPECT_EQ(st.rows_written + st.queue_overflow, pushed);
  }
  // Every expected sample is either a row or inside a recorded gap.
  const auto rows = count(db, "SELECT COUNT(*) FROM robot_state");
  const auto missing = count(db, "SELECT COALESCE(SUM(count), 0) FROM gaps WHERE table_name = 'robot_state'");
  EXPECT_EQ(rows + missing, 20'001);
  EXPECT_EQ(static_cast<std::uint64_t>(rows), accepted);
  EXPECT_EQ(count(db, "SELECT COALESCE(SUM(value), 0) FROM events WHERE kind = 'overflow'"),
            static_cast<std::int64_t>(pushed - static_cast<std::uint64_t>(rows)));
  EXPECT_GE(count(db, "SELECT COUNT(*) FROM gaps WHERE from_seq <= 5000 AND to_seq >= 5099"), 1);
}

TEST(SessionLogger, TrialLifecycleValidationAndMetrics) {
  ScratchDir d;
  auto o = options(d);
  o.auto_open_session = false;
  SessionLogger log(o, test_tables());
  auto r = log.start_trial({"s1", 1, "vf"});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("no session"), std::string::npos) << r.message;
  EXPECT_FALSE(log.start_session("bad id!").ok);
  EXPECT_FALSE(log.stop_session().ok);
  ASSERT_TRUE(log.start_session("trials").ok);
  r = log.start_session("other");
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("trials is open"), std::string::npos) << r.message;
  EXPECT_FALSE(log.start_trial({"s1", 4, "vf"}).ok);
  EXPECT_FALSE(log.start_trial({"s1", 1, "guided"}).ok);
  EXPECT_FALSE(log.start_trial({"", 1, "vf"}).ok);
  EXPECT_FALSE(log.stop_trial("completed", straight()).ok);  // none running
  for (int i = 0; i < 100; ++i) log.push(robot_row(i));      // before the trial
  r = log.start_trial({"s1", 1, "vf"});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(log.status().trial_id, 1u);
  r = log.start_trial({"s2", 2, "free"});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("trial 1"), std::string::npos) << r.message;
  EXPECT_FALSE(log.stop_session().ok);  // a trial is running
  for (int i = 100; i < 1100; ++i) log.push(robot_row(i));
  EXPECT_FALSE(log.stop_trial("maybe", straight()).ok);
  r = log.stop_trial("completed", straight());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NE(r.message.find("tracking error mean 2.000 mm"), std::string::npos) << r.message;
  for (int i = 1100; i < 1200; ++i) log.push(robot_row(i));  // after the trial
  log.flush();
  const auto db = log.status().database;
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM robot_state WHERE trial = 1"), 1000);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM robot_state"), 1200);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM trials WHERE end_ns IS NOT NULL AND outcome = 'completed' AND task = 1 AND condition = 'vf'"), 1);
  Connection c(db, Connection::Mode::kReadOnly);
  EXPECT_NEAR(std::stod(c.scalar_text("SELECT value FROM metrics WHERE trial = 1 AND name = 'tracking_error_mean'")), 2e-3, 1e-9);
  EXPECT_NEAR(std::stod(c.scalar_text("SELECT value FROM metrics WHERE trial = 1 AND name = 'force_b_mean_abs'")), 0.3, 1e-9);
  EXPECT_NEAR(std::stod(c.scalar_text("SELECT value FROM metrics WHERE trial = 1 AND name = 'force_n_mean_abs'")), 0.4, 1e-9);
  const auto summary = nlohmann::json::parse(c.scalar_text("SELECT summary FROM trials WHERE id = 1"));
  EXPECT_EQ(summary["topics"]["robot_state"]["rows"], 1000);
  EXPECT_EQ(summary["topics"]["robot_state"]["missing"], 0);
  EXPECT_EQ(summary["reference"], "test");
  ASSERT_TRUE(log.stop_session().ok);
  EXPECT_FALSE(std::filesystem::exists(log.state_file()));
}

TEST(SessionLogger, LatchedValuesReceivedBeforeASessionAreRecordedInIt) {
  ScratchDir d;
  auto tables = test_tables();
  tables[1].latched = true;  // pretend the heartbeat table is a latched topic (e.g. the path)
  SessionLogger log(options(d), tables);
  log.push(Row{1, 1, 5, 0, {std::string("old"), std::int64_t{1}}});
  log.push(Row{1, 2, 5, 0, {std::string("current"), std::int64_t{2}}});
  log.push(Row{1, 3, 6, 0, {std::string("other writer"), std::int64_t{3}}});
  log.push(robot_row(0));  // not latched: lost without a session
  log.flush();
  ASSERT_TRUE(log.start_session("latched").ok);
  log.flush();
  const auto db = log.status().database;
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM heartbeat"), 2);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM heartbeat WHERE name = 'current' AND writer = 5"), 1);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM robot_state"), 0);
  EXPECT_EQ(log.stats().discarded_no_session, 4u);
}

TEST(SessionLogger, AutoOpensASessionForATrial) {
  ScratchDir d;
  SessionLogger log(options(d), test_tables());
  const auto r = log.start_trial({"s1", 3, "free"});
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NE(r.message.find("opened session"), std::string::npos);
  EXPECT_FALSE(log.status().session_id.empty());
}

TEST(SessionLogger, ResumesTheOpenSessionAndTrialAfterARestart) {
  ScratchDir d;
  std::filesystem::path db;
  {
    SessionLogger log(options(d), test_tables());
    ASSERT_TRUE(log.start_session("resume").ok);
    ASSERT_TRUE(log.start_trial({"s1", 1, "free"}).ok);
    for (int i = 0; i < 1000; ++i) log.push(robot_row(i));
    log.flush();
    db = log.status().database;
    EXPECT_TRUE(std::filesystem::exists(log.state_file()));
  }  // the process goes away with the session open (tests/wiring/logger_sigkill_test.sh kills it for real)
  SessionLogger log(options(d), test_tables());
  EXPECT_NE(log.resume_note().find("resumed session resume"), std::string::npos) << log.resume_note();
  const auto st = log.status();
  EXPECT_EQ(st.session_id, "resume");
  EXPECT_TRUE(st.trial_active);
  EXPECT_EQ(st.trial_id, 1u);
  EXPECT_EQ(st.subject, "s1");
  for (int i = 900; i < 1000; ++i) log.push(robot_row(i));    // history re-sent: duplicates, dropped
  for (int i = 1500; i < 2000; ++i) log.push(robot_row(i));  // 500 samples lost while down
  const auto r = log.stop_trial("completed", straight());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM robot_state WHERE trial = 1"), 1500);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM gaps WHERE reason = 'restart' AND from_seq = 1000 AND to_seq = 1499 AND count = 500 AND trial = 1"), 1);
  EXPECT_EQ(count(db, "SELECT COUNT(DISTINCT seq) FROM robot_state"), 1500);
  EXPECT_EQ(log.stats().per_table[0].duplicates, 100u);
  EXPECT_EQ(count(db, "SELECT restarts FROM sessions"), 1);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM events WHERE kind = 'resume'"), 1);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM metrics WHERE trial = 1 AND name = 'samples' AND value = 1500"), 1);
}

// A robot_state row of `writer` received at `recv_ns` (wall clock).
Row robot_row_of(std::int64_t seq, std::uint64_t writer, std::int64_t recv_ns) {
  Row r = robot_row(seq);
  r.writer = writer;
  r.recv_ns = recv_ns;
  return r;
}

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// A publisher restarted during a trial (issue 15, item 6): its old writer is lost, a new
// one takes over on the same topic; the outage is a gaps row with reason writer_lost and
// the trial summary, the stop's reply and the session's close count it. One lost in a
// later trial and never replaced is closed, estimated, at that trial's stop.
TEST(SessionLogger, APublishersOutageIsAWriterLostGapCountedInTheSummaries) {
  ScratchDir d;
  SessionLogger log(options(d), test_tables());
  ASSERT_TRUE(log.start_session("outage").ok);
  ASSERT_TRUE(log.start_trial({"s1", 1, "vf"}).ok);
  const std::int64_t t0 = wall_ns() - 20'000'000'000;  // the first publisher's samples, 1 kHz, in the past
  for (int i = 0; i < 1000; ++i) log.push(robot_row_of(i, 42, t0 + std::int64_t{i} * 1'000'000));
  log.writer_event(0, 42, false);  // its participant's lease ran out
  log.writer_event(0, 43, true);
  for (int i = 1500; i < 2000; ++i) log.push(robot_row_of(i, 43, t0 + std::int64_t{i} * 1'000'000));  // continues the tick numbering
  log.writer_event(1, 77, false);  // a heartbeat writer: no seq, an event only
  auto r = log.stop_trial("completed", straight());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NE(r.message.find("robot_state 1500 rows, 500 missing"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("gaps: robot_state 500 in 1 (writer_lost)"), std::string::npos) << r.message;
  const auto db = log.status().database;
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM gaps WHERE reason = 'writer_lost' AND writer = 42 AND from_seq = 1000 "
                      "AND to_seq = 1499 AND count = 500 AND estimated = 0 AND trial = 1 "
                      "AND detail LIKE 'writer lost after seq 999;%500 missing by seq'"),
            1);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM events WHERE kind = 'writer_lost' AND table_name = 'robot_state' AND detail = 'writer 42'"), 1);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM events WHERE kind = 'writer_matched' AND detail = 'writer 43'"), 1);
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM events WHERE kind = 'writer_lost' AND table_name = 'heartbeat'"), 1);
  {
    Connection c(db, Connection::Mode::kReadOnly);
    const auto summary = nlohmann::json::parse(c.scalar_text("SELECT summary FROM trials WHERE id = 1"));
    const auto& rs = summary["topics"]["robot_state"];
    EXPECT_EQ(rs["missing"], 500);
    EXPECT_EQ(rs["gaps"], 1);
    EXPECT_EQ(rs["expected"], 2000);
    EXPECT_EQ(rs["by_reason"]["writer_lost"]["missing"], 500);
    EXPECT_EQ(rs["by_reason"]["writer_lost"]["estimated"], false);
    EXPECT_FALSE(summary["topics"]["heartbeat"].contains("by_reason"));
  }
  EXPECT_EQ(log.stats().total.writers_lost, 1u);  // heartbeat writers are not streams
  EXPECT_EQ(log.stats().per_table[0].writer_lost_missing, 500u);

  // Trial 2: writer 43 is lost and nobody takes over before the stop.
  ASSERT_TRUE(log.start_trial({"s1", 2, "vf"}).ok);
  for (int i = 2000; i < 2200; ++i) log.push(robot_row_of(i, 43, t0 + std::int64_t{i} * 1'000'000));
  log.flush();
  log.writer_event(0, 43, false);
  r = log.stop_trial("completed", straight());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NE(r.message.find("(writer_lost (estimated))"), std::string::npos) << r.message;
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM gaps WHERE reason = 'writer_lost' AND writer = 43 AND from_seq = 2200 "
                      "AND estimated = 1 AND trial = 2 AND count > 0 AND detail LIKE '%(the trial stop)%'"),
            1);
  r = log.stop_session();
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NE(r.message.find("2 gaps"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("writer_lost: 2 gaps"), std::string::npos) << r.message;
}

// A database of the previous schema (no gaps.detail) gets the new columns when reopened.
TEST(SessionLogger, AnOlderDatabaseGetsTheGapDetailColumns) {
  ScratchDir d;
  const auto file = d.path() / "old.sqlite";
  {
    Connection c(file, Connection::Mode::kCreate);
    c.exec("CREATE TABLE gaps (id INTEGER PRIMARY KEY, topic TEXT NOT NULL, table_name TEXT NOT NULL, writer INTEGER NOT NULL, "
           "from_seq INTEGER NOT NULL, to_seq INTEGER NOT NULL, count INTEGER NOT NULL, detected_ns INTEGER NOT NULL, "
           "trial INTEGER, reason TEXT NOT NULL)");
    c.exec("INSERT INTO gaps (topic, table_name, writer, from_seq, to_seq, count, detected_ns, reason) "
           "VALUES ('avf/robot_state', 'robot_state', 1, 5, 6, 2, 0, 'sequence')");
  }
  SessionDatabase db(file, "old", test_tables(), 0);
  db.begin();
  db.insert_gap({0, 1, 10, 19, 10, GapReason::kWriterLost, true, "estimated"}, 1, 0);
  db.commit();
  EXPECT_EQ(count(file, "SELECT COUNT(*) FROM gaps WHERE estimated = 1 AND detail = 'estimated'"), 1);
  EXPECT_EQ(count(file, "SELECT COUNT(*) FROM gaps WHERE estimated = 0 AND detail IS NULL"), 1);
  EXPECT_EQ(db.gap_totals(), "2 gaps, 12 samples missing (sequence: 1 gaps, 2 samples, writer_lost: 1 gaps, 10 samples)");
}

TEST(SessionLogger, BrokenStateFileIsReportedAndIgnored) {
  ScratchDir d;
  const auto o = options(d);
  std::filesystem::create_directories(o.database_dir);
  std::ofstream(o.database_dir / "current_session.json") << "{\"session_id\": \"gone\"}";
  SessionLogger log(o, test_tables());
  EXPECT_NE(log.resume_note().find("missing"), std::string::npos) << log.resume_note();
  EXPECT_TRUE(log.status().session_id.empty());
}

// tests/lab/fault_matrix.py's count of the samples missing by seq: per writer, a new part
// where the seq falls more than 1000 below the one before, and per part its span less the
// distinct seqs received.
std::int64_t missing_by_seq(const std::filesystem::path& db, const std::string& table, int trial) {
  Connection c(db, Connection::Mode::kReadOnly);
  Statement st(c, "SELECT writer, seq FROM " + table + " WHERE trial = ? ORDER BY id");
  st.bind(1, std::int64_t{trial});
  std::map<std::pair<std::int64_t, int>, std::set<std::int64_t>> parts;
  std::map<std::int64_t, std::int64_t> last;
  std::map<std::int64_t, int> part;
  while (st.step()) {
    const auto w = st.integer(0), s = st.integer(1);
    if (last.count(w) != 0 && s < last[w] - 1000) ++part[w];
    last[w] = s;
    parts[{w, part[w]}].insert(s);
  }
  std::int64_t missing = 0;
  for (const auto& [key, seqs] : parts) missing += (*seqs.rbegin() - *seqs.begin() + 1) - static_cast<std::int64_t>(seqs.size());
  return missing;
}

// robot-driver restarted during a trial: the tick numbering of a living writer starts
// again. Every sample missing by seq, before and after, is in a gap row.
TEST(SessionLogger, ATickNumberingThatStartsAgainKeepsEveryLossInAGapRow) {
  ScratchDir d;
  SessionLogger log(options(d), test_tables());
  ASSERT_TRUE(log.start_trial({"s1", 1, "vf"}).ok);
  const std::int64_t t0 = wall_ns();  // received during the trial (its events are the trial's by time)
  auto push = [&](int from, int to, std::int64_t at_ns) {
    for (int i = from; i <= to; ++i) log.push(robot_row_of(i, 42, at_ns + std::int64_t{i - from} * 1'000'000));
  };
  push(30'000, 30'499, t0);
  push(30'510, 31'999, t0 + 510'000'000);  // 10 lost before the restart
  push(3, 100, t0 + 2'700'000'000);        // the driver's new tick
  push(105, 2'000, t0 + 2'802'000'000);    // 4 lost after it
  const auto r = log.stop_trial("completed", straight());
  ASSERT_TRUE(r.ok) << r.message;
  const auto db = log.status().database;
  EXPECT_EQ(missing_by_seq(db, "robot_state", 1), 14);
  EXPECT_EQ(count(db, "SELECT COALESCE(SUM(count), 0) FROM gaps WHERE trial = 1 AND table_name = 'robot_state'"), 14);
  // The restart is recorded: an event with the seqs either side and the silence, the
  // trial summary's count, the stop's reply, the heartbeat's counter.
  EXPECT_EQ(count(db, "SELECT COUNT(*) FROM events WHERE kind = 'seq_restart' AND table_name = 'robot_state' "
                      "AND abs(value - 0.701) < 1e-6 AND detail LIKE 'writer 42: seq went back from 31999 to 3 on the "
                      "same writer, 0.701 s after its previous sample: its numbering started again%'"),
            1);
  Connection c(db, Connection::Mode::kReadOnly);
  const auto summary = nlohmann::json::parse(c.scalar_text("SELECT summary FROM trials WHERE id = 1"));
  EXPECT_EQ(summary["topics"]["robot_state"]["seq_restarts"], 1);
  EXPECT_EQ(summary["topics"]["robot_state"]["missing"], 14);
  EXPECT_NE(r.message.find("; seq started again: robot_state 1"), std::string::npos) << r.message;
  EXPECT_EQ(log.stats().total.seq_restarts, 1u);
  EXPECT_EQ(log.stats().total.out_of_order, 0u);
}

// The trial stop reads the trial's robot states for its metrics (issue 15, the soak: the
// logger's RSS grew in steps at trial stops): into a buffer of exactly the trial's size.
TEST(SessionLogger, TheTrialSamplesAreReadIntoABufferOfTheTrialsSize) {
  ScratchDir d;
  SessionDatabase db(d.path() / "m.sqlite", "m", test_tables(), 0);
  auto trial_of = [&db](int rows) {
    db.begin();
    const auto id = db.start_trial({0, "m", "s1", 1, "vf", 0, std::nullopt, ""});
    for (int i = 0; i < rows; ++i) {
      Row r = robot_row(i);
      r.trial = static_cast<std::uint32_t>(id);
      db.insert_row(r);
    }
    db.commit();
    return id;
  };
  const auto first = trial_of(10'000), shorter = trial_of(6'000);
  std::vector<TrialSample> v;
  db.robot_samples(first, v);
  EXPECT_EQ(v.size(), 10'000u);
  EXPECT_EQ(v.capacity(), v.size());
  const auto* storage = v.data();
  db.robot_samples(shorter, v);  // a shorter trial: the same storage
  EXPECT_EQ(v.size(), 6'000u);
  EXPECT_EQ(v.capacity(), 10'000u);
  EXPECT_EQ(v.data(), storage);
}

// Over trials of the session, the trial stop's memory is the longest trial's, held and
// reused: 72 B per robot state (TrialSample) + 8 B (its tracking error).
TEST(SessionLogger, TheTrialStopsMemoryIsTheLongestTrialsAndReused) {
  ScratchDir d;
  SessionLogger log(options(d), test_tables());
  std::int64_t seq = 0;
  std::vector<std::size_t> held;
  for (const int rows : {3'000, 5'000, 4'000, 5'000}) {
    ASSERT_TRUE(log.start_trial({"s1", 1, "vf"}).ok);
    for (int i = 0; i < rows; ++i) log.push(robot_row(seq++));
    const auto r = log.stop_trial("completed", straight());
    ASSERT_TRUE(r.ok) << r.message;
    held.push_back(log.stats().trial_buffer_bytes);
  }
  constexpr std::size_t kPerSample = sizeof(TrialSample) + sizeof(double);
  EXPECT_EQ(kPerSample, 80u);
  EXPECT_EQ(held, (std::vector<std::size_t>{3'000 * kPerSample, 5'000 * kPerSample, 5'000 * kPerSample,
                                            5'000 * kPerSample}));
}

}  // namespace
}  // namespace avf::logger
