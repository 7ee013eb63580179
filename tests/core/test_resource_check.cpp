// config::writable_directory_problem / writable_file_problem: what --check-config and
// the start of a service say about a directory or state file the configuration names.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "avf/core/resource_check.hpp"

namespace avf::config {
namespace {

namespace fs = std::filesystem;

class ResourceCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("avf_resource_check_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "a_file") << "x";
  }
  void TearDown() override {
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add);
    if (fs::exists(dir_ / "locked")) fs::permissions(dir_ / "locked", fs::perms::owner_all, fs::perm_options::add);
    fs::remove_all(dir_);
  }
  fs::path dir_;
};

TEST_F(ResourceCheck, AnExistingDirectoryAndOneThatCanBeCreatedAreUsable) {
  EXPECT_EQ(writable_directory_problem(dir_), std::nullopt);
  EXPECT_EQ(writable_directory_problem(dir_ / "new" / "deeper"), std::nullopt);
  EXPECT_FALSE(fs::exists(dir_ / "new")) << "a check creates nothing";
}

TEST_F(ResourceCheck, AFileWhereADirectoryIsNamedIsRefusedNamingIt) {
  const auto p = writable_directory_problem(dir_ / "a_file");
  ASSERT_TRUE(p.has_value());
  EXPECT_NE(p->find("a_file is not a directory"), std::string::npos) << *p;
  const auto below = writable_directory_problem(dir_ / "a_file" / "sessions");
  ASSERT_TRUE(below.has_value());
  EXPECT_NE(below->find("cannot create"), std::string::npos) << *below;
  EXPECT_NE(below->find("a_file is not a directory"), std::string::npos) << *below;
}

TEST_F(ResourceCheck, ADirectoryThisUserMayNotWriteIsRefused) {
  if (::geteuid() == 0) GTEST_SKIP() << "root may write anywhere";
  fs::create_directories(dir_ / "locked");
  fs::permissions(dir_ / "locked", fs::perms::owner_read | fs::perms::owner_exec);
  const auto p = writable_directory_problem(dir_ / "locked");
  ASSERT_TRUE(p.has_value());
  EXPECT_NE(p->find("not writable"), std::string::npos) << *p;
  EXPECT_TRUE(writable_directory_problem(dir_ / "locked" / "child").has_value());
}

TEST_F(ResourceCheck, AStateFileMustBeARegularFileInAWritableDirectory) {
  EXPECT_EQ(writable_file_problem(dir_ / "a_file"), std::nullopt);
  EXPECT_EQ(writable_file_problem(dir_ / "var" / "state.json"), std::nullopt);
  const auto is_dir = writable_file_problem(dir_);
  ASSERT_TRUE(is_dir.has_value());
  EXPECT_NE(is_dir->find("not a regular file"), std::string::npos) << *is_dir;
  const auto under_file = writable_file_problem(dir_ / "a_file" / "state.json");
  ASSERT_TRUE(under_file.has_value());
  EXPECT_NE(under_file->find("cannot write"), std::string::npos) << *under_file;
}

}  // namespace
}  // namespace avf::config
