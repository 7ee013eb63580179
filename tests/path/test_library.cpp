// The path library on disk (common/path/src/library.cpp): atomic writes, crash safety,
// the persisted active path.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <fstream>

#include "avf/path/library.hpp"
namespace avf::path {
namespace {

namespace fs = std::filesystem;

std::vector<DemoSample> arc_demo(double radius, double turns, int n) {
  std::vector<DemoSample> d;
  for (int k = 0; k < n; ++k) {
    const double th = 2 * M_PI * turns * k / (n - 1);
    d.push_back({k * 1e-3, Eigen::Vector3d(radius * std::cos(th), radius * std::sin(th), 0.0),
                 Eigen::Vector3d(0, 0, -1)});
  }
  return d;
}

class LibraryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("avf_library_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(LibraryTest, AddListLoadSelectAndReopen) {
  const auto demo = arc_demo(0.05, 0.5, 3000);
  const auto p = Path::fit(demo, {});
  std::string a, b;
  {
    Library lib(dir_);
    a = lib.add(p, "Half circle", &demo, {{"resample_step", 0.001}});
    b = lib.add(Path::fit(arc_demo(0.03, 0.25, 2000), {}), "quarter", nullptr, {});
    ASSERT_EQ(lib.list().size(), 2u);
    EXPECT_EQ(lib.record(a).name, "Half circle");
    EXPECT_TRUE(lib.record(a).has_demonstration);
    EXPECT_FALSE(lib.record(b).has_demonstration);
    EXPECT_EQ(lib.select(a).version, 1u);
    EXPECT_EQ(lib.select(b).version, 2u);
    EXPECT_EQ(lib.select(a).version, 3u);
  }
  Library again(dir_);  // as after a restart
  EXPECT_EQ(again.list().size(), 2u);
  EXPECT_TRUE(again.broken().empty());
  EXPECT_EQ(again.active().id, a);
  EXPECT_EQ(again.active().version, 3u);
  const auto loaded = again.load(a);
  EXPECT_DOUBLE_EQ(loaded.length(), p.length());
  EXPECT_EQ(loaded.position(0.07), p.position(0.07));
  // The demonstration was kept beside the path, sample for sample.
  const auto back = demonstration_from_csv(dir_ / (a + ".demo.csv"));
  ASSERT_EQ(back.size(), demo.size());
  EXPECT_EQ(back[1234].position, demo[1234].position);
}

TEST_F(LibraryTest, DeleteAndImport) {
  Library lib(dir_);
  const auto p = Path::fit(arc_demo(0.05, 0.5, 3000), {});
  const auto a = lib.add(p, "one", nullptr, {});
  const auto b = lib.add(p, "two", nullptr, {});
  lib.select(a);
  EXPECT_THROW(lib.remove(a), PathError);  // active
  lib.remove(b);
  EXPECT_FALSE(lib.contains(b));
  EXPECT_FALSE(fs::exists(dir_ / (b + ".path.json")));
  EXPECT_THROW(lib.remove("no-such-path"), PathError);
  const fs::path file = dir_.parent_path() / ("avf_import_" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << p.to_json().dump();
  const auto c = lib.import_file(file);
  EXPECT_NEAR(lib.load(c).length(), p.length(), 0.0);
  std::ofstream(file) << "{\"format\": \"avf-path\"";
  EXPECT_THROW(lib.import_file(file), PathError);
  EXPECT_EQ(lib.list().size(), 2u);  // nothing added by the malformed import
  fs::remove(file);
}

TEST_F(LibraryTest, BrokenFilesAreReportedNotLoaded) {
  {
    Library lib(dir_);
    lib.add(Path::fit(arc_demo(0.05, 0.5, 3000), {}), "good", nullptr, {});
  }
  std::ofstream(dir_ / "junk.path.json") << "{ not json";
  Library lib(dir_);
  EXPECT_EQ(lib.list().size(), 1u);
  ASSERT_EQ(lib.broken().size(), 1u);
  EXPECT_NE(lib.broken()[0].find("junk.path.json"), std::string::npos);
}

TEST_F(LibraryTest, CrashDuringAWriteLeavesEveryEarlierPathIntact) {
  std::string first;
  double first_length = 0;
  {
    Library lib(dir_);
    const auto p = Path::fit(arc_demo(0.05, 0.5, 3000), {});
    first = lib.add(p, "first", nullptr, {});
    first_length = p.length();
    lib.select(first);
  }
  // A child process writes a large path and is killed halfway through the file.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    Library lib(dir_);
    Library::set_write_hook([](const fs::path& f, std::size_t written) {
      if (f.string().find(".path.json") != std::string::npos && written > 100'000) ::raise(SIGKILL);
    });
    const auto big = Path::fit(arc_demo(0.08, 0.9, 20000), {.table_step = 2e-5});
    lib.add(big, "second", nullptr, {});
    lib.select("");
    ::_exit(0);  // not reached
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child was meant to die mid-write";
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  bool temporary_left = false;
  for (const auto& e : fs::directory_iterator(dir_)) temporary_left |= e.path().filename().string().rfind(".tmp-", 0) == 0;
  EXPECT_TRUE(temporary_left) << "the crash should have left a partial temporary file";

  Library lib(dir_);
  EXPECT_TRUE(lib.broken().empty());
  ASSERT_EQ(lib.list().size(), 1u);
  EXPECT_EQ(lib.list()[0].id, first);
  EXPECT_DOUBLE_EQ(lib.load(first).length(), first_length);
  EXPECT_EQ(lib.active().id, first);
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << "temporary file not cleaned";
  }
}

}  // namespace
}  // namespace avf::path
