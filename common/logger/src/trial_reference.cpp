#include "avf/logger/trial_reference.hpp"

#include <stdexcept>

namespace avf::logger {

ReferenceSource reference_source_from_string(const std::string& name) {
  if (name == "path_topic") return ReferenceSource::kPathTopic;
  if (name == "task_file") return ReferenceSource::kTaskFile;
  throw std::invalid_argument("metrics reference must be path_topic or task_file, got '" + name + "'");
}

std::filesystem::path TrialReferences::task_file(int task) const {
  return tasks_dir_ / ("task" + std::to_string(task) + ".json");
}

const path::TaskDefinition* TrialReferences::task_definition(int task, std::string& why) {
  if (auto it = tasks_.find(task); it != tasks_.end()) return &it->second;
  try {
    return &tasks_.emplace(task, path::load_task(task_file(task))).first->second;
  } catch (const std::exception& e) {
    why = e.what();  // not kept: a file fixed later is read on the next trial
    return nullptr;
  }
}

std::optional<MetricsReference> TrialReferences::resolve(int task, const TopicPath* topic, std::string& why) {
  MetricsReference ref;
  std::string task_why;
  const auto* def = task_definition(task, task_why);
  if (source_ == ReferenceSource::kPathTopic && topic != nullptr) {
    if (topic->error.empty()) {
      ref.path = topic->path;
      ref.source = topic->source;
    } else {
      why = "path topic unusable: " + topic->error + "; ";
    }
  }
  if (ref.path.empty()) {
    if (def == nullptr) {
      why += "no Path received and the task file is unusable: " + task_why;
      return std::nullopt;
    }
    ref.path = def->path;
    ref.source = "task file: " + task_file(task).string();
  }
  if (def != nullptr) {
    ref.plane_normal = def->plane.normal;
    if (task == 2 || task == 3) {  // task 1 (tracing a curve) has no targets to mark
      for (const auto& t : def->targets) ref.targets.push_back(t.centre);
    }
  } else {
    ref.plane_normal = fit_plane_normal(ref.path);
    ref.source += " (plane fitted to the path; no targets: " + task_why + ")";
  }
  return ref;
}

}  // namespace avf::logger
