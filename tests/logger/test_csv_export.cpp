// vfctl export's core: a session database as CSV files (csv_export.hpp).
#include <gtest/gtest.h>

#include <fstream>

#include "avf/logger/csv_export.hpp"
#include "logger_test_util.hpp"

namespace avf::logger {
namespace {

using namespace test;

TEST(CsvExport, OneFilePerTableWithTheRightRowCounts) {
  ScratchDir d;
  std::filesystem::path db;
  {
    SessionLogger log(options(d), test_tables());
    ASSERT_TRUE(log.start_session("export").ok);
    ASSERT_TRUE(log.start_trial({"s1", 1, "vf"}).ok);
    for (int i = 0; i < 321; ++i) log.push(robot_row(i));
    ASSERT_TRUE(log.stop_trial("aborted", straight()).ok);
    db = log.status().database;
    ASSERT_TRUE(log.stop_session().ok);
  }
  const auto counts = export_csv(db, d.path() / "csv");
  EXPECT_EQ(counts.at("robot_state"), 321u);
  EXPECT_EQ(counts.at("trials"), 1u);
  EXPECT_EQ(counts.at("gaps"), 0u);
  EXPECT_EQ(counts.at("metrics"), static_cast<std::size_t>(count(db, "SELECT COUNT(*) FROM metrics")));
  EXPECT_GT(counts.at("metrics"), 5u);
  std::ifstream in(d.path() / "csv" / "robot_state.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("id,recv_ns,trial,writer,stamp_ns,seq,tip_position_0", 0), 0u) << line;
  std::getline(in, line);
  EXPECT_NE(line.find("\"a,b \"\"q\"\"\""), std::string::npos) << line;  // RFC 4180 quoting
  std::size_t lines = 2;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, 322u);

  try {
    export_csv(d.path() / "nope.sqlite", d.path() / "x");
    ADD_FAILURE() << "no error for a missing database";
  } catch (const ExportError& e) {
    EXPECT_NE(std::string(e.what()).find("no session database"), std::string::npos) << e.what();
  }
  std::ofstream(d.path() / "garbage.sqlite") << "this is not an SQLite file, just some text long enough to look like a header......";
  try {
    export_csv(d.path() / "garbage.sqlite", d.path() / "y");
    ADD_FAILURE() << "no error for a corrupt database";
  } catch (const ExportError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be read"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace avf::logger
