// The session topics' converters (avf/dds/session_msg.hpp): which commands reach the
// logger, the condition names both ways, the reply, the SessionState, and the Path
// sample as a metrics reference.
#include <gtest/gtest.h>

#include "avf/dds/path_msg.hpp"
#include "avf/dds/session_msg.hpp"

namespace avf::dds {
namespace {

using Kind = logger::LoggerCommand::Kind;

msg::SessionCommand command(msg::CommandKind kind, const std::string& target = "") {
  msg::SessionCommand c;
  c.command_id(17);
  c.kind(kind);
  c.target(target);
  c.subject("P03");
  c.task(2);
  c.condition(msg::CONDITION_FREE);
  c.text("completed");
  return c;
}

TEST(SessionMsg, OnlyTheLoggersCommandsBecomeLoggerCommands) {
  EXPECT_EQ(logger_command_from_msg(command(msg::COMMAND_SESSION_START))->kind, Kind::kSessionStart);
  EXPECT_EQ(logger_command_from_msg(command(msg::COMMAND_SESSION_STOP))->kind, Kind::kSessionStop);
  EXPECT_EQ(logger_command_from_msg(command(msg::COMMAND_TRIAL_STOP))->kind, Kind::kTrialStop);
  const auto t = logger_command_from_msg(command(msg::COMMAND_TRIAL_START, "experiment-logger"));
  ASSERT_TRUE(t);
  EXPECT_EQ(t->kind, Kind::kTrialStart);
  EXPECT_EQ(t->trial.subject, "P03");
  EXPECT_EQ(t->trial.task, 2);
  EXPECT_EQ(t->trial.condition, "free");
  EXPECT_EQ(t->text, "completed");
  EXPECT_FALSE(logger_command_from_msg(command(msg::COMMAND_TRIAL_START, "robot-driver")));
  EXPECT_FALSE(logger_command_from_msg(command(msg::COMMAND_PATH_SELECT)));
  EXPECT_FALSE(logger_command_from_msg(command(msg::COMMAND_EMG_CALIBRATE_REST)));
}

TEST(SessionMsg, ConditionNamesBothWays) {
  for (auto c : {msg::CONDITION_NONE, msg::CONDITION_FREE, msg::CONDITION_VF}) {
    EXPECT_EQ(condition_from_name(condition_name(c)), c);
  }
  EXPECT_STREQ(condition_name(msg::CONDITION_VF), "vf");
  EXPECT_EQ(condition_from_name("anything"), msg::CONDITION_NONE);
}

TEST(SessionMsg, ReplyEchoesTheIdAndCutsTheMessage) {
  const auto r = reply_to(17, "path-server", false, std::string(700, 'x'));
  EXPECT_EQ(r.command_id(), 17u);
  EXPECT_EQ(r.responder(), "path-server");
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.message().size(), 511u);
  EXPECT_GT(r.stamp_ns(), 0);
}

TEST(SessionMsg, SessionState) {
  logger::SessionStatus s;
  s.session_id = "lab";
  s.trial_active = true;
  s.trial_id = 3;
  s.subject = "P01";
  s.task = 3;
  s.condition = "vf";
  s.trial_started_ns = 99;
  msg::SessionState m;
  session_state_to_msg(s, m);
  EXPECT_EQ(m.session_id(), "lab");
  EXPECT_TRUE(m.trial_active());
  EXPECT_EQ(m.trial_id(), 3u);
  EXPECT_EQ(m.task(), 3u);
  EXPECT_EQ(m.condition(), msg::CONDITION_VF);
  EXPECT_EQ(m.trial_started_ns(), 99);
}

TEST(SessionMsg, PathSampleAsAMetricsReference) {
  msg::Path empty;
  EXPECT_FALSE(topic_path_from_msg(empty)) << "no path published";

  std::vector<path::Path::Sample> samples;
  for (int i = 0; i <= 100; ++i) {
    samples.push_back({i * 1e-3, Eigen::Vector3d(i * 1e-3, 0, 0), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()});
  }
  msg::Path m;
  path_to_msg(path::Path::from_samples(samples, false), m);
  m.path_id("line");
  m.version(4);
  const auto good = topic_path_from_msg(m);
  ASSERT_TRUE(good);
  EXPECT_TRUE(good->error.empty()) << good->error;
  EXPECT_EQ(good->source, "path topic: line v4");
  EXPECT_NEAR(good->path.length(), 0.1, 1e-12);

  m.samples()[50].e_t({0, 0, 1});  // a frame that is not orthonormal
  const auto bad = topic_path_from_msg(m);
  ASSERT_TRUE(bad);
  EXPECT_FALSE(bad->error.empty());
  EXPECT_TRUE(bad->path.empty());
}

}  // namespace
}  // namespace avf::dds
