// path-server's converters (avf/dds/path_msg.hpp): its commands, the library index and
// the active path's sample, including the sample of an unreadable active path.
#include <gtest/gtest.h>

#include "avf/dds/path_msg.hpp"

namespace avf::dds {
namespace {

using Kind = path::LibraryCommand::Kind;

msg::SessionCommand command(msg::CommandKind kind, const std::string& text) {
  msg::SessionCommand c;
  c.kind(kind);
  c.text(text);
  return c;
}

TEST(PathMsg, PathCommands) {
  EXPECT_EQ(library_command_from_msg(command(msg::COMMAND_PATH_RECORD_START, ""))->kind, Kind::kRecordStart);
  EXPECT_EQ(library_command_from_msg(command(msg::COMMAND_PATH_RECORD_STOP, ""))->kind, Kind::kRecordStop);
  EXPECT_EQ(library_command_from_msg(command(msg::COMMAND_PATH_DELETE, "a"))->kind, Kind::kDelete);
  EXPECT_EQ(library_command_from_msg(command(msg::COMMAND_PATH_IMPORT, "{}"))->kind, Kind::kImport);
  const auto s = library_command_from_msg(command(msg::COMMAND_PATH_SELECT, "circle-1"));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->kind, Kind::kSelect);
  EXPECT_EQ(s->text, "circle-1");
  EXPECT_FALSE(library_command_from_msg(command(msg::COMMAND_TRIAL_START, "")));
}

TEST(PathMsg, IndexHoldsAtMost256Entries) {
  path::LibraryIndex index{"p7", 9, true, {}};
  for (int i = 0; i < 300; ++i) index.entries.push_back({"p" + std::to_string(i), std::string(200, 'n'), "", 0.1, i % 2 == 0});
  msg::PathLibraryIndex m;
  index_to_msg(index, m);
  EXPECT_EQ(m.active_id(), "p7");
  EXPECT_EQ(m.active_version(), 9u);
  EXPECT_TRUE(m.recording());
  ASSERT_EQ(m.entries().size(), 256u);
  EXPECT_EQ(m.entries()[0].name().size(), 127u);
  EXPECT_TRUE(m.entries()[0].has_demonstration());
}

TEST(PathMsg, ActivePathSample) {
  msg::Path m;
  std::string error;
  EXPECT_TRUE(active_path_to_msg({"", 3, "", std::nullopt, ""}, m, error)) << "no active path";
  EXPECT_EQ(m.version(), 3u);
  EXPECT_EQ(m.samples().size(), 0u);

  std::vector<path::Path::Sample> samples;
  for (int i = 0; i <= 10; ++i) {
    samples.push_back({i * 1e-3, Eigen::Vector3d(i * 1e-3, 0, 0), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()});
  }
  ASSERT_TRUE(active_path_to_msg({"line", 4, "a line", path::Path::from_samples(samples, false), ""}, m, error));
  EXPECT_EQ(m.path_id(), "line");
  EXPECT_EQ(m.name(), "a line");
  EXPECT_EQ(m.version(), 4u);
  EXPECT_EQ(m.samples().size(), 11u);
  EXPECT_GT(m.stamp_ns(), 0);

  // Unreadable: the version only, no stamp, and the reason.
  EXPECT_FALSE(active_path_to_msg({"gone", 5, "", std::nullopt, "no such file"}, m, error));
  EXPECT_EQ(error, "no such file");
  EXPECT_EQ(m.version(), 5u);
  EXPECT_EQ(m.stamp_ns(), 0);
  EXPECT_EQ(m.samples().size(), 0u);
  EXPECT_EQ(m.path_id().size(), 0u);
}

}  // namespace
}  // namespace avf::dds
