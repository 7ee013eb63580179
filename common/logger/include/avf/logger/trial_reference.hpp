// The reference a stopped trial's metrics are computed against (docs/logger.md, "Trial
// metrics"): the path the fixture rendered (the newest Path topic sample) or the task
// file's path, and the task file's drawing plane and targets. Without DDS: the service
// converts the Path message into a TopicPath and hands it in.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "avf/logger/metrics.hpp"
#include "avf/path/tasks.hpp"

namespace avf::logger {

// logger.metrics.reference: where the reference path comes from.
enum class ReferenceSource {
  kPathTopic,  // the Path topic's path, the task file's if none usable was received
  kTaskFile,   // always the task file's path
};

// "path_topic" | "task_file"; throws std::invalid_argument for anything else.
ReferenceSource reference_source_from_string(const std::string& name);

// The newest sample of the Path topic, as the service converted it.
struct TopicPath {
  path::Path path;     // empty if the message could not be converted
  std::string source;  // "path topic: <id> v<version>"
  std::string error;   // why it could not be converted ("" if it could)
};

class TrialReferences {
 public:
  TrialReferences(std::filesystem::path tasks_dir, ReferenceSource source)
      : tasks_dir_(std::move(tasks_dir)), source_(source) {}

  // The reference of a trial of `task`. `topic`: the newest Path topic sample with at
  // least two samples, nullptr if there is none. Returns nullopt with the reason in
  // `why` when neither the topic nor the task file gives a path; `why` may also carry a
  // note when a usable reference is returned (an unusable topic path was passed over).
  // Task 1 has no target metrics; a reference without its task file gets a plane fitted
  // to the path and no targets. A task file that loads is read once and kept.
  std::optional<MetricsReference> resolve(int task, const TopicPath* topic, std::string& why);

  // <tasks_dir>/task<N>.json
  std::filesystem::path task_file(int task) const;

 private:
  const path::TaskDefinition* task_definition(int task, std::string& why);

  std::filesystem::path tasks_dir_;
  ReferenceSource source_;
  std::map<int, path::TaskDefinition> tasks_;
};

}  // namespace avf::logger
