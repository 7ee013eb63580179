#include "avf/sim/operator_params.hpp"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "avf/sim/trial_runner.hpp"

namespace avf::sim {

namespace {

std::string table_json(const std::vector<Subject>& subjects) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& s : subjects) j.push_back({{"id", s.id}, {"seed", s.seed}, {"skill", s.skill}});
  return j.dump();
}

}  // namespace

void declare_subjects(config::Section& s, std::string_view key, std::vector<Subject>& subjects) {
  const std::string path =
      s.path_prefix().empty() ? std::string(key) : s.path_prefix() + "." + std::string(key);
  config::BindState& state = s.state();
  state.docs.push_back({path, "object[]", table_json(subjects), "", "at least 1",
                        "subject table: SessionState.subject names one; its seed and skill make the simulated person"});
  state.docs.push_back({path + "[].id", "string", "required", "", "unique, not empty", "subject id (e.g. S01)"});
  state.docs.push_back({path + "[].seed", "integer", "required", "", "[0, inf)",
                        "seed of the subject's tremor, drift, aim and muscle noise"});
  state.docs.push_back({path + "[].skill", "number", "required", "", "[0, 1]",
                        "0 novice .. 1 expert (noise x (1.5 - skill), speed x (0.8 + 0.4 skill))"});
  const nlohmann::json* j = s.raw(key);
  if (j == nullptr) return;  // the default table
  if (!j->is_array()) {
    state.issues.push_back({path, std::string("expected an array of {\"id\", \"seed\", \"skill\"} objects, got ") +
                                      j->type_name() + " " + j->dump()});
    return;
  }
  if (j->empty()) {
    state.issues.push_back({path, "needs at least one subject"});
    return;
  }
  const std::size_t issues_before = state.issues.size();
  std::vector<Subject> table;
  for (std::size_t i = 0; i < j->size(); ++i) {
    const nlohmann::json& e = (*j)[i];
    const std::string at = path + "[" + std::to_string(i) + "]";
    config::Section element(&e, at, state);  // not an object: recorded under `at`
    if (e.is_object()) {
      for (const char* k : {"id", "seed", "skill"})
        element.require(e.contains(k) && !e[k].is_null(), k, "missing (every subject has id, seed and skill)");
    }
    Subject subject;
    subject.id.clear();
    element.string("id", subject.id, "subject id");
    element.integer("seed", subject.seed, {.min = 0}, "", "seed");
    element.number("skill", subject.skill, {.min = 0.0, .max = 1.0}, "", "skill");
    element.finish();
    if (e.is_object() && e.contains("id") && e["id"].is_string()) {
      element.require(!subject.id.empty(), "id", "must not be empty");
      const auto same = std::find_if(table.begin(), table.end(), [&](const Subject& o) { return o.id == subject.id; });
      if (!subject.id.empty() && same != table.end())
        element.require(false, "id",
                        "\"" + subject.id + "\" is already " + std::string(key) + "[" +
                            std::to_string(same - table.begin()) + "]");
    }
    table.push_back(std::move(subject));
  }
  if (state.issues.size() == issues_before) subjects = std::move(table);
}

void OperatorParams::declare(config::Section& top) {
  top.section("sim_operator", "sim-operator: the simulated surgeon", [this](config::Section& s) {
    s.path("tasks_dir", tasks_dir, "directory of the task files task1.json .. task3.json");
    s.integer("autostart", autostart, {.min = 0, .max = 3}, "",
              "start this task at once (tests without experiment-logger); 0: wait for SessionState");
    s.string("autostart_subject", autostart_subject, "subject id used by autostart");
    s.number("drive_period_s", drive_period_s, {.min = 0.001, .max = 0.1}, "s",
             "muscle drive published every this much simulated time");
    s.number("pedal_period_s", pedal_period_s, {.min = 0.01, .max = 0.5}, "s",
             "pedal republished at least this often (simulated time; wall time while no robot state arrives)");
    s.boolean("reset_robot", reset_robot,
              "before each trial ask robot-driver to put the robot back at its start pose (simulation), "
              "so that every trial starts from the same state");
    s.number("settle_s", settle_s, {.min = 0.0, .max = 10.0}, "s",
             "simulated time the hand holds the tool at the reset pose before the task starts");
    s.number("reset_timeout_s", reset_timeout_s, {.min = 0.1, .max = 60.0}, "s",
             "wall-clock wait for robot-driver's answer; without one the trial starts where the tool is");
    s.number("stop_retry_s", stop_retry_s, {.min = 0.1, .max = 60.0}, "s",
             "a trial stop without experiment-logger's answer is sent again after this long (10 times at most)");
    declare_subjects(s, "subjects", subjects);
    s.section("surgeon", "the model (common/sim/include/avf/sim/surgeon.hpp)",
              [this](config::Section& m) { surgeon.declare(m); });
    s.require(autostart == 0 || find_subject(autostart_subject) != nullptr, "autostart_subject",
              "'" + autostart_subject + "' is not in subjects");
    for (int k = 1; k <= 3; ++k) {
      const auto f = tasks_dir / ("task" + std::to_string(k) + ".json");
      s.require(std::filesystem::exists(f), "tasks_dir", "no " + f.string());
    }
  });
}

std::vector<config::Issue> OperatorParams::check_resources() const {
  // Missing files are already issues of the binding (above); this reads them.
  for (int k = 1; k <= 3; ++k) {
    if (!std::filesystem::exists(tasks_dir / ("task" + std::to_string(k) + ".json"))) return {};
  }
  try {
    (void)load_tasks(tasks_dir);
  } catch (const config::ConfigError& e) {
    return e.issues();
  }
  return {};
}

const Subject* OperatorParams::find_subject(std::string_view id) const {
  for (const auto& s : subjects)
    if (s.id == id) return &s;
  return nullptr;
}

const Subject& OperatorParams::subject_or_first(std::string_view id) const {
  const Subject* s = find_subject(id);
  return s != nullptr ? *s : subjects.front();
}

}  // namespace avf::sim
