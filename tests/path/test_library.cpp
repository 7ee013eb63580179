// The path library on disk (common/path/src/library.cpp): atomic writes, crash safety,
// the persisted active path.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <fstream>

#include "avf/path/library.hpp"
#include "path_test_util.hpp"

namespace avf::path {
namespace {

using test::error_of;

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

// Issue 15: a real path file is hundreds of kilobytes; the bound is 16 MiB, refused
// before the file is read, and a message never quotes its bytes raw.
TEST_F(LibraryTest, ImportTakesRealSizesAndRefusesBeyondTheBound) {
  Library lib(dir_);
  FitOptions fine;
  fine.table_step = 5e-5;  // 0.9 turns of a 5 cm circle at 50 um: ~5600 table samples, ~1.7 MB
  const auto p = Path::fit(arc_demo(0.05, 0.9, 8000), fine);
  auto j = p.to_json();
  j["metadata"] = {{"name", "big arc"}};
  const std::string text = j.dump(1);
  ASSERT_GT(text.size(), 200'000u) << "the test wants a file of real size";
  const auto id = lib.import_text(text, "test");
  EXPECT_EQ(lib.record(id).name, "big arc");
  EXPECT_NEAR(lib.load(id).length(), p.length(), 0.0);

  // Over the bound: refused by size, from memory and from a file (sparse: not written).
  const std::string over(kMaxPathFileBytes + 1, ' ');
  const std::string m = error_of([&] { lib.import_text(over, "cmd"); });
  EXPECT_NE(m.find("cmd: 16777217 bytes, more than the 16777216 bytes (16 MiB) a path file may have"), std::string::npos)
      << m;
  const fs::path sparse = dir_.parent_path() / ("avf_sparse_" + std::to_string(::getpid()) + ".json");
  { std::ofstream(sparse) << "{}"; }
  fs::resize_file(sparse, kMaxPathFileBytes + 10);
  const std::string f = error_of([&] { lib.import_file(sparse); });
  EXPECT_NE(f.find("the file has 16777226 bytes, more than the 16777216 bytes"), std::string::npos) << f;
  fs::remove(sparse);

  // Binary instead of JSON: the message escapes what the parser quotes.
  const std::string b = error_of([&] { lib.import_text(std::string("{\"format\": \x01\xfe\xff}"), "bin"); });
  EXPECT_NE(b.find("bin: not a JSON path file"), std::string::npos) << b;
  for (unsigned char c : b) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << int(c) << " in " << b;
  EXPECT_EQ(lib.list().size(), 1u);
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

// Found by fuzz_path_library (docs/reliability.md, Fuzzing, findings 6 and 7): the
// version of active.json was read with get<uint32_t>(): 1.2e20 was undefined behaviour,
// -1 became 4294967295 and 4294967295 wrapped to 0 on the next selection (the version
// must increase on every selection). A version that is not an integer in
// [0, 2^32 - 2] (Library::kMaxVersion) is refused as a broken file: no active path, version 0.
TEST_F(LibraryTest, AnActiveVersionThatIsNotAnIntegerInRangeIsRefused) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1.2e20", "1.2e+20"}, {"4294967295", "4294967295"}, {"-1", "-1"}, {"2.5", "2.5"}, {"\"7\"", "\"7\""},
      {"1e400", ""}};  // not JSON at all: the parser's error
  for (const auto& [version, shown] : cases) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "active.json") << R"({"id": "", "version": )" << version << "}\n";
    Library lib(dir_);
    ASSERT_EQ(lib.broken().size(), 1u) << version;
    EXPECT_NE(lib.broken()[0].find("active.json"), std::string::npos) << lib.broken()[0];
    if (!shown.empty()) {
      EXPECT_NE(lib.broken()[0].find("version " + shown + " is not an integer in [0, 4294967294]"),
                std::string::npos)
          << lib.broken()[0];
    }
    EXPECT_EQ(lib.active().version, 0u) << version;
    EXPECT_EQ(lib.select("").version, 1u) << version;
  }
}

TEST_F(LibraryTest, TheLargestVersionIsKeptAndASelectionBeyondItRefused) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "active.json") << R"({"id": "", "version": 4294967294})" << "\n";
  Library lib(dir_);
  EXPECT_TRUE(lib.broken().empty());
  EXPECT_EQ(lib.active().version, 4294967294u);
  EXPECT_PATH_ERROR(lib.select(""), "version 4294967294 is the largest");
  EXPECT_EQ(lib.active().version, 4294967294u);  // kept, and on disk
  EXPECT_EQ(Library(dir_).active().version, 4294967294u);
}

// A number beyond a double (1e400) makes nlohmann's parser throw out_of_range, not
// parse_error: it escaped parse_path_json (vfctl path import, a task file) as an
// exception of another type than PathError.
TEST(PathJson, ANumberBeyondADoubleIsAPathError) {
  EXPECT_PATH_ERROR(parse_path_json(R"({"length": 1e400})", "big.path.json"), "big.path.json: not a JSON path file");
  EXPECT_PATH_ERROR(parse_path_json(R"({"length": 1e400})", "big.path.json"), "1e400");
}

}  // namespace
}  // namespace avf::path
