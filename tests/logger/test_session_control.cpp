// The logger's control side: each command kind reaches its SessionLogger call, the
// status line and the heartbeat counters read what the core reports.
#include <gtest/gtest.h>

#include <map>

#include "avf/logger/session_control.hpp"
#include "logger_test_util.hpp"

namespace avf::logger {
namespace {

using Kind = LoggerCommand::Kind;

TEST(SessionControl, CommandsReachTheCore) {
  test::ScratchDir d;
  SessionLogger core(test::options(d), test::test_tables());
  const auto ref = test::straight();
  auto r = apply(core, {Kind::kSessionStart, "s1", {}}, ref);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(core.status().session_id, "s1");
  r = apply(core, {Kind::kTrialStart, "", {"P01", 2, "vf"}}, ref);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(core.status().trial_active);
  EXPECT_EQ(core.status().subject, "P01");
  EXPECT_EQ(core.status().condition, "vf");
  r = apply(core, {Kind::kTrialStop, "completed", {}}, ref);
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_FALSE(core.status().trial_active);
  r = apply(core, {Kind::kSessionStop, "", {}}, ref);
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(core.status().session_id.empty());
  r = apply(core, {Kind::kSessionStop, "", {}}, ref);
  EXPECT_FALSE(r.ok) << "stopping no session is refused by the core";
}

// The soak's FAULT that never cleared: trials went on being recorded "completed" with
// metrics. A trial whose robot enters FAULT is aborted with the reason, and none starts
// while the robot is in FAULT.
TEST(SessionControl, ARobotFaultAbortsTheTrialAndRefusesTheNext) {
  test::ScratchDir d;
  SessionLogger core(test::options(d), test::test_tables());
  const auto ref = test::straight();
  RobotFaultWatch fault;
  ASSERT_TRUE(apply(core, {Kind::kSessionStart, "s1", {}}, ref, &fault).ok);
  ASSERT_TRUE(apply(core, {Kind::kTrialStart, "", {"P01", 1, "vf"}}, ref, &fault).ok);
  std::uint64_t tick = 0;
  fault.observe(false, 100);
  EXPECT_FALSE(fault.take_entry(tick));
  fault.observe(true, 101);
  fault.observe(true, 102);  // still the same FAULT
  ASSERT_TRUE(fault.take_entry(tick));
  EXPECT_EQ(tick, 101u);
  EXPECT_FALSE(fault.take_entry(tick));
  const auto r = abort_trial_for_fault(core, tick, ref);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->ok) << r->message;
  EXPECT_NE(r->message.find("aborted: robot-driver entered FAULT at tick 101"), std::string::npos) << r->message;
  EXPECT_FALSE(core.status().trial_active);
  EXPECT_FALSE(abort_trial_for_fault(core, tick, ref).has_value());  // no trial: nothing to abort
  const auto refused = apply(core, {Kind::kTrialStart, "", {"P01", 1, "vf"}}, ref, &fault);
  EXPECT_FALSE(refused.ok);
  EXPECT_NE(refused.message.find("robot-driver is in FAULT (since tick 101"), std::string::npos) << refused.message;
  fault.observe(false, 5000);  // cleared (a reset)
  EXPECT_TRUE(apply(core, {Kind::kTrialStart, "", {"P01", 1, "vf"}}, ref, &fault).ok);
  const auto db = core.status().database;
  ASSERT_TRUE(apply(core, {Kind::kTrialStop, "completed", {}}, ref, &fault).ok);
  core.flush();
  EXPECT_EQ(test::count(db, "SELECT COUNT(*) FROM trials WHERE outcome = 'aborted' AND "
                            "json_extract(summary, '$.abort_reason') LIKE 'robot-driver entered FAULT at tick 101%'"),
            1);
  EXPECT_EQ(test::count(db, "SELECT COUNT(*) FROM trials WHERE outcome = 'completed'"), 1);
  EXPECT_EQ(test::count(db, "SELECT COUNT(*) FROM events WHERE kind = 'trial_stop' AND detail LIKE 'aborted: robot-driver%'"), 1);
}

TEST(SessionControl, StatusLine) {
  SessionStatus s;
  WriterStats st;
  st.rows_written = 12;
  st.total.missing = 3;
  EXPECT_EQ(status_line(s, st), "no session; 12 rows, 3 missing");
  s.session_id = "lab-1";
  EXPECT_EQ(status_line(s, st), "session lab-1; 12 rows, 3 missing");
  s.trial_active = true;
  s.trial_id = 4;
  s.subject = "P02";
  s.task = 3;
  s.condition = "free";
  EXPECT_EQ(status_line(s, st), "session lab-1, trial 4 (P02, task 3, free); 12 rows, 3 missing");
}

TEST(SessionControl, CountersNameTheControlStreamsOnly) {
  WriterStats st;
  st.rows_written = 100;
  st.max_commit_ms = 2.2;  // rounded up
  st.per_table.resize(3);
  st.per_table[0].received = 10;
  st.per_table[0].missing = 1;
  st.per_table[2].received = 30;
  std::vector<TableSchema> tables(3);
  tables[0].name = "robot_state";
  tables[1].name = "heartbeat";
  tables[2].name = "fixture_state";
  std::map<std::string, std::uint64_t> c;
  for (const auto& [name, value] : counters(st, tables, 7)) c[name] = value;
  EXPECT_EQ(c.at("rows_written"), 100u);
  EXPECT_EQ(c.at("commit_ms_max"), 3u);
  EXPECT_EQ(c.at("robot_state_received"), 10u);
  EXPECT_EQ(c.at("robot_state_missing"), 1u);
  EXPECT_EQ(c.at("fixture_state_received"), 30u);
  EXPECT_EQ(c.count("heartbeat_received"), 0u);
  EXPECT_EQ(c.count("fixture_command_received"), 0u);  // no such table here
  EXPECT_EQ(c.at("trial_id"), 7u);
}

// The heartbeat says how many writers the logger saw and then lost (a killed publisher).
TEST(SessionControl, CountersIncludeTheWritersLost) {
  WriterStats st;
  st.total.writers_lost = 3;
  std::map<std::string, std::uint64_t> c;
  for (const auto& [name, value] : counters(st, {}, 0)) c[name] = value;
  ASSERT_EQ(c.count("writers_lost_total"), 1u);
  EXPECT_EQ(c.at("writers_lost_total"), 3u);
}

}  // namespace
}  // namespace avf::logger
