// Unit tests of sim-operator's configuration (common/sim/src/operator_params.cpp): the
// subject table as a JSON array of objects, each problem named by its key path.
#include <gtest/gtest.h>

#include <string>

#include "avf/sim/operator_params.hpp"

namespace avf::sim {
namespace {

// Binds {"sim_operator": {"tasks_dir": "tasks", <body>}} as if in configs/; returns the
// problems ("" when none), one "key: reason" a line.
std::string problems(const std::string& body, OperatorParams& p) {
  const auto j = nlohmann::json::parse("{\"sim_operator\": {\"tasks_dir\": \"tasks\"" + (body.empty() ? "" : ", " + body) + "}}");
  try {
    config::bind_or_throw(j, std::string(AVF_SOURCE_DIR) + "/configs", "test",
                          [&p](config::Section& top) { p.declare(top); });
  } catch (const config::ConfigError& e) {
    std::string out;
    for (const auto& i : e.issues()) out += i.key + ": " + i.reason + "\n";
    return out;
  }
  return "";
}

std::string problems(const std::string& body) {
  OperatorParams p;
  return problems(body, p);
}

TEST(OperatorParams, TheSubjectTableIsAnArrayOfObjects) {
  OperatorParams p;
  ASSERT_EQ(problems(R"("subjects": [{"id": "S01", "seed": 1, "skill": 0.5}, {"id": "X", "seed": 42, "skill": 0}])", p), "");
  ASSERT_EQ(p.subjects.size(), 2u);
  EXPECT_EQ(p.subjects[1].id, "X");
  EXPECT_EQ(p.subjects[1].seed, 42u);
  EXPECT_EQ(p.subjects[1].skill, 0.0);
  ASSERT_NE(p.find_subject("X"), nullptr);
  EXPECT_EQ(p.find_subject("X")->seed, 42u);
  EXPECT_EQ(p.find_subject("S02"), nullptr);
  // Absent: the default table.
  OperatorParams d;
  ASSERT_EQ(problems("", d), "");
  EXPECT_EQ(d.subjects.size(), 3u);
  EXPECT_EQ(d.subjects[0].id, "S01");
}

TEST(OperatorParams, TheShippedConfigurationBinds) {
  const auto j = config::read_json_file(std::string(AVF_SOURCE_DIR) + "/configs/sim-operator.json");
  OperatorParams p;
  nlohmann::json ours = nlohmann::json::object();  // the file's other sections are the service shell's
  ours["sim_operator"] = j.at("sim_operator");
  EXPECT_NO_THROW(config::bind_or_throw(ours, std::string(AVF_SOURCE_DIR) + "/configs", "sim-operator.json",
                                        [&p](config::Section& top) { p.declare(top); }));
  ASSERT_EQ(p.subjects.size(), 5u);
  EXPECT_EQ(p.subjects[4].id, "S05");
  EXPECT_EQ(p.subjects[4].seed, 5u);
  EXPECT_EQ(p.subjects[4].skill, 0.6);
}

TEST(OperatorParams, EveryMalformedEntryIsNamedByItsKeyPath) {
  const std::string ok = R"({"id": "S01", "seed": 1, "skill": 0.5})";
  auto table = [&](const std::string& third) { return "\"subjects\": [" + ok + ", {\"id\": \"S02\", \"seed\": 2, \"skill\": 0.3}, " + third + "]"; };
  auto names = [](const std::string& issues, const std::string& what) {
    return issues.find(what) != std::string::npos;
  };
  std::string e = problems(table(R"({"id": "S03", "seed": 3, "skill": 1.5})"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2].skill: value 1.5 is out of range [0, 1]")) << e;
  e = problems(table(R"({"id": "S03", "seed": -3, "skill": 0.5})"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2].seed: value -3 is out of range")) << e;
  e = problems(table(R"({"id": "S03", "seed": 3.5, "skill": 0.5})"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2].seed: expected an integer")) << e;
  e = problems(table(R"({"id": "S03", "skill": 0.5})"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2].seed: missing")) << e;
  e = problems(table(R"({"id": 3, "seed": 3, "skill": 0.5})"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2].id: expected a string")) << e;
  e = problems(table(R"({"id": "", "seed": 3, "skill": 0.5})"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2].id: must not be empty")) << e;
  e = problems(table(R"({"id": "S01", "seed": 3, "skill": 0.5})"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2].id: \"S01\" is already subjects[0]")) << e;
  e = problems(table(R"({"id": "S03", "seed": 3, "skill": 0.5, "skil": 1})"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2].skil: unknown key")) << e;
  e = problems(table(R"("S03:3:0.7")"));
  EXPECT_TRUE(names(e, "sim_operator.subjects[2]: expected an object")) << e;
  // The old "id:seed:skill,..." string is refused as a whole.
  e = problems(R"("subjects": "S01:1:0.5,S02:2:0.3")");
  EXPECT_TRUE(names(e, "sim_operator.subjects: expected an array of {\"id\", \"seed\", \"skill\"} objects, got string"))
      << e;
  e = problems(R"("subjects": [])");
  EXPECT_TRUE(names(e, "sim_operator.subjects: needs at least one subject")) << e;
  // Several problems at once, each with its own path; the table is left as it was.
  OperatorParams p;
  e = problems(R"("subjects": [{"id": "A", "seed": 1, "skill": 2}, {"id": "B", "seed": 1, "skill": -1}])", p);
  EXPECT_TRUE(names(e, "subjects[0].skill")) << e;
  EXPECT_TRUE(names(e, "subjects[1].skill")) << e;
  EXPECT_EQ(p.subjects.size(), 3u);
}

TEST(OperatorParams, TheAutostartSubjectMustBeInTheTable) {
  const std::string e = problems(R"("autostart": 1, "autostart_subject": "S09")");
  EXPECT_NE(e.find("sim_operator.autostart_subject: 'S09' is not in subjects"), std::string::npos) << e;
  EXPECT_EQ(problems(R"("autostart": 1, "autostart_subject": "S02")"), "");
}

TEST(OperatorParams, TheDocsListTheTableAndItsElementKeys) {
  const auto docs = config::document([](config::Section& top) {
    OperatorParams p;
    p.declare(top);
  });
  auto row = [&](const std::string& key) {
    for (const auto& d : docs)
      if (d.key == key) return d;
    return config::ParamDoc{};
  };
  EXPECT_EQ(row("sim_operator.subjects").type, "object[]");
  EXPECT_EQ(row("sim_operator.subjects").default_value,
            R"([{"id":"S01","seed":1,"skill":0.5},{"id":"S02","seed":2,"skill":0.3},{"id":"S03","seed":3,"skill":0.7}])");
  EXPECT_EQ(row("sim_operator.subjects[].skill").range, "[0, 1]");
  EXPECT_EQ(row("sim_operator.subjects[].seed").type, "integer");
  EXPECT_EQ(row("sim_operator.subjects[].id").type, "string");
}

}  // namespace
}  // namespace avf::sim
