// Configuration binding: good files, and each kind of bad file.
#include <gtest/gtest.h>

#include <fstream>

#include "avf/core/config.hpp"

namespace avf::config {
namespace {

struct Sample {
  double gain = 2.0;
  std::int64_t count = 3;
  bool enabled = false;
  std::string mode = "fast";
  double offsets[3] = {0, 0, 0};
  double k_n = 100.0;
  std::filesystem::path dir = "data";

  void declare(Section& top) {
    top.section("ctrl", "controller", [this](Section& s) {
      s.number("gain", gain, {.min = 0.0, .max = 10.0, .min_exclusive = true}, "N/m", "gain");
      s.integer("count", count, {.min = 1, .max = 5}, "", "count");
      s.boolean("enabled", enabled, "switch");
      s.string("mode", mode, "mode", {"fast", "slow"});
      s.numbers("offsets", offsets, 3, {.min = -1, .max = 1}, "m", "offsets");
      s.path("dir", dir, "data directory");
      s.section("corridor", "nested", [this](Section& c) {
        c.number("k_n", k_n, {.min = 0.0, .min_exclusive = true}, "N/m", "stiffness");
      });
      s.require(gain * static_cast<double>(count) <= 20.0, "gain", "gain * count must be <= 20");
    });
  }
};

std::vector<Issue> bind_issues(const std::string& text, Sample& s) {
  try {
    bind_or_throw(nlohmann::json::parse(text), "/etc/avf", "test.json",
                  [&s](Section& top) { s.declare(top); });
  } catch (const ConfigError& e) {
    return e.issues();
  }
  return {};
}

TEST(Config, GoodFileSetsEveryValue) {
  Sample s;
  const auto issues = bind_issues(R"({"ctrl": {"gain": 4.5, "count": 4, "enabled": true,
      "mode": "slow", "offsets": [0.1, -0.2, 0.3], "dir": "paths",
      "corridor": {"k_n": 250}}})", s);
  ASSERT_TRUE(issues.empty()) << issues[0].key << ": " << issues[0].reason;
  EXPECT_DOUBLE_EQ(s.gain, 4.5);
  EXPECT_EQ(s.count, 4);
  EXPECT_TRUE(s.enabled);
  EXPECT_EQ(s.mode, "slow");
  EXPECT_DOUBLE_EQ(s.offsets[1], -0.2);
  EXPECT_DOUBLE_EQ(s.k_n, 250.0);
  EXPECT_EQ(s.dir, std::filesystem::path("/etc/avf/paths"));  // relative to the file
}

TEST(Config, MissingKeysKeepTheirDefaults) {
  Sample s;
  EXPECT_TRUE(bind_issues(R"({"ctrl": {}})", s).empty());
  EXPECT_DOUBLE_EQ(s.gain, 2.0);
  EXPECT_EQ(s.count, 3);
  EXPECT_DOUBLE_EQ(s.k_n, 100.0);
}

TEST(Config, WrongTypeNamesTheKey) {
  Sample s;
  const auto issues = bind_issues(R"({"ctrl": {"gain": "high", "enabled": 1}})", s);
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].key, "ctrl.gain");
  EXPECT_NE(issues[0].reason.find("expected a number"), std::string::npos);
  EXPECT_EQ(issues[1].key, "ctrl.enabled");
  EXPECT_DOUBLE_EQ(s.gain, 2.0);  // a rejected value never lands
}

TEST(Config, OutOfRangeNamesKeyValueAndRange) {
  Sample s;
  const auto issues = bind_issues(R"({"ctrl": {"gain": 0, "count": 9, "corridor": {"k_n": -5}}})", s);
  ASSERT_EQ(issues.size(), 3u);
  EXPECT_EQ(issues[0].key, "ctrl.gain");
  EXPECT_NE(issues[0].reason.find("(0, 10]"), std::string::npos) << issues[0].reason;
  EXPECT_EQ(issues[1].key, "ctrl.count");
  EXPECT_NE(issues[1].reason.find("9"), std::string::npos);
  EXPECT_EQ(issues[2].key, "ctrl.corridor.k_n");
}

TEST(Config, ArrayOfWrongSizeOrElement) {
  Sample s;
  auto issues = bind_issues(R"({"ctrl": {"offsets": [0.1, 0.2]}})", s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "ctrl.offsets");
  issues = bind_issues(R"({"ctrl": {"offsets": [0.1, 5, 0]}})", s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "ctrl.offsets[1]");
  EXPECT_DOUBLE_EQ(s.offsets[0], 0.0);  // all or nothing
}

TEST(Config, UnknownKeyIsAnError) {
  Sample s;
  const auto issues = bind_issues(R"({"ctrl": {"gian": 3}, "extra": 1})", s);
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].key, "ctrl.gian");
  EXPECT_EQ(issues[1].key, "extra");
}

TEST(Config, ChoiceAndCrossFieldRule) {
  Sample s;
  auto issues = bind_issues(R"({"ctrl": {"mode": "medium"}})", s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "ctrl.mode");
  issues = bind_issues(R"({"ctrl": {"gain": 9, "count": 5}})", s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_NE(issues[0].reason.find("gain * count"), std::string::npos);
}

TEST(Config, SectionThatIsNotAnObject) {
  Sample s;
  const auto issues = bind_issues(R"({"ctrl": [1, 2]})", s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "ctrl");
}

TEST(Config, MalformedJsonGivesLineAndColumn) {
  const auto file = std::filesystem::temp_directory_path() / "avf_test_malformed.json";
  {
    std::ofstream out(file);
    out << "{\n  \"ctrl\": {\n    \"gain\": 3,,\n  }\n}\n";
  }
  try {
    read_json_file(file);
    FAIL() << "malformed JSON accepted";
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.issues().size(), 1u);
    EXPECT_NE(e.issues()[0].reason.find("line 3"), std::string::npos) << e.issues()[0].reason;
  }
  std::filesystem::remove(file);
}

// Found by fuzz_path_json and fuzz_config (tests/fuzz): a number beyond the range of a
// double makes nlohmann's parser throw out_of_range, not parse_error; it escaped
// read_json_file, and a service ended with std::terminate instead of exit 2 and a message.
TEST(Config, NumberBeyondADoubleIsAConfigErrorWithItsLine) {
  const auto file = std::filesystem::temp_directory_path() / "avf_test_overflow.json";
  {
    std::ofstream out(file);
    out << "{\n  \"ctrl\": {\n    \"gain\": 1e400\n  }\n}\n";
  }
  try {
    read_json_file(file);
    FAIL() << "1e400 accepted";
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.issues().size(), 1u);
    EXPECT_NE(e.issues()[0].reason.find("1e400"), std::string::npos) << e.issues()[0].reason;
    EXPECT_NE(e.issues()[0].reason.find("line 3"), std::string::npos) << e.issues()[0].reason;
  } catch (const std::exception& e) {
    FAIL() << "not a ConfigError: " << e.what();
  }
  std::filesystem::remove(file);
}

// Found by fuzz_config with AVF_FUZZ_STRICT_MESSAGES=1: nlohmann's parse error quotes the
// last bytes it read, raw (here a stray 0xEF), and an undeclared key was echoed as it
// was (here a control character); a message never carries raw input bytes.
TEST(Config, MessagesCarryNoRawBytes) {
  const auto printable = [](const std::string& text) {
    for (unsigned char c : text) {
      if (c != '\n' && (c < 0x20 || c >= 0x7f)) return false;
    }
    return true;
  };
  const auto file = std::filesystem::temp_directory_path() / "avf_test_raw_bytes.json";
  {
    std::ofstream out(file, std::ios::binary);
    out << "\xef\x01{}";
  }
  try {
    read_json_file(file);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(printable(e.what())) << e.what();
    EXPECT_NE(std::string(e.what()).find("\\xef"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
  Sample s;
  const auto issues = bind_issues("{\"ctrl\": {\"\\u0001gain\": 1}}", s);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_TRUE(printable(issues[0].key)) << issues[0].key;
  EXPECT_EQ(issues[0].key, "ctrl.\\x01gain");
}

TEST(Config, MissingFile) {
  EXPECT_THROW(read_json_file("/nonexistent/avf.json"), ConfigError);
}

TEST(Config, DocumentationListsEveryKeyWithDefaults) {
  Sample s;
  const auto docs = document([&s](Section& top) { s.declare(top); });
  ASSERT_EQ(docs.size(), 7u);
  EXPECT_EQ(docs[0].key, "ctrl.gain");
  EXPECT_EQ(docs[0].default_value, "2");
  EXPECT_EQ(docs[0].range, "(0, 10]");
  EXPECT_EQ(docs[6].key, "ctrl.corridor.k_n");
  const auto md = docs_to_markdown(docs);
  EXPECT_NE(md.find("| `ctrl.mode` | string | `\"fast\"` |"), std::string::npos) << md;
}

}  // namespace
}  // namespace avf::config
