// sim-operator's configuration (the "sim_operator" section): the task files, the subject
// table, the trial's timing and the surgeon model. Declared once: type, default, unit,
// bounds and description serve the file, --print-config-schema and
// docs/configuration.md.
//
// The subject table is a JSON array of objects, each element bound and checked key by
// key with its path in the message:
//   "subjects": [{"id": "S01", "seed": 1, "skill": 0.5}, {"id": "S02", "seed": 2, "skill": 0.3}]
//   -> "sim_operator.subjects[1].skill: value 1.5 is out of range [0, 1]"
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/sim/params.hpp"

namespace avf::sim {

// One simulated subject: SessionState.subject names it; seed and skill make the person.
struct Subject {
  std::string id;
  std::uint64_t seed = 1;
  double skill = 0.5;  // [0, 1]
};

// Declares `key` of `s` as a table of subjects: a non-empty JSON array of objects with
// exactly the keys id (non-empty, unique), seed (integer >= 0) and skill (in [0, 1]).
// Absent, `subjects` keeps its value; with any problem (each recorded under its key path,
// e.g. "sim_operator.subjects[2].skill") it is left as it was.
void declare_subjects(config::Section& s, std::string_view key, std::vector<Subject>& subjects);

struct OperatorParams {
  std::filesystem::path tasks_dir = "tasks";
  std::int64_t autostart = 0;  // task number; 0: wait for SessionState
  std::string autostart_subject = "S01";
  double drive_period_s = 0.005;
  double pedal_period_s = 0.05;
  bool reset_robot = true;
  double settle_s = 0.5;
  double reset_timeout_s = 3.0;
  double stop_retry_s = 2.0;
  std::vector<Subject> subjects = {{"S01", 1, 0.5}, {"S02", 2, 0.3}, {"S03", 3, 0.7}};
  SurgeonParams surgeon;

  // Declares the "sim_operator" section of `top`.
  void declare(config::Section& top);
  // What the start needs of the files named, for --check-config and the start alike:
  // task1.json .. task3.json in tasks_dir load (load_tasks' checks).
  std::vector<config::Issue> check_resources() const;
  // The subject called `id`, or nullptr.
  const Subject* find_subject(std::string_view id) const;
  // The subject called `id`, or the table's first when there is none of that name.
  const Subject& subject_or_first(std::string_view id) const;
};

}  // namespace avf::sim
