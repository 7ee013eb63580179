#include "avf/path/path_server_core.hpp"

#include <algorithm>

#include "avf/core/escape.hpp"
#include "avf/path/tasks.hpp"

namespace avf::path {

namespace {

// A recording the recorder accepts (max_samples) is never refused by the fit for its size.
PathServerOptions fit_accepts_recordings(PathServerOptions o) {
  o.fit.max_samples = std::max(o.fit.max_samples, o.max_samples);
  return o;
}

}  // namespace

PathServerCore::PathServerCore(PathServerOptions options)
    : options_(fit_accepts_recordings(std::move(options))),
      library_(options_.library_dir),
      // 50: the longest run of lost states the recorder tolerates as one gap.
      recorder_({options_.max_samples, options_.max_lost_fraction, 50}) {}

std::optional<CommandOutcome> PathServerCore::add_default_task_if_idle() {
  std::lock_guard lock(mutex_);
  if (!library_.active().id.empty() || options_.default_task.empty()) return std::nullopt;
  try {
    const auto task = load_task(options_.default_task);
    const auto id = library_.add(task.path, task.curve_name, &task.demonstration,
                                 {{"task_file", options_.default_task.string()}});
    library_.select(id);
    return CommandOutcome{true, "no active path: added and selected " + id + " from " + options_.default_task.string(),
                          true};
  } catch (const std::exception& e) {
    return CommandOutcome{false, e.what(), false};
  }
}

void PathServerCore::add_state(std::uint64_t seq, double t, const Eigen::Vector3d& tip, const Eigen::Vector3d& axis) {
  std::lock_guard lock(mutex_);
  if (recorder_.recording()) recorder_.add(seq, t, tip, axis);
}

bool PathServerCore::recording() const {
  std::lock_guard lock(mutex_);
  return recorder_.recording();
}

std::optional<CommandOutcome> PathServerCore::on_pedal(bool pressed) {
  if (!options_.teach_with_pedal) return std::nullopt;
  const bool recording = this->recording();
  if (pressed && !recording) return run(false, [&] { return start_recording("pedal demonstration"); });
  if (!pressed && recording) return run(false, [&] { return stop_recording(); });
  return std::nullopt;
}

CommandOutcome PathServerCore::handle(const LibraryCommand& c) {
  using Kind = LibraryCommand::Kind;
  switch (c.kind) {
    case Kind::kRecordStart:
      return run(false, [&] { return start_recording(c.text.empty() ? "demonstration" : c.text); });
    case Kind::kRecordStop: return run(false, [&] { return stop_recording(); });
    case Kind::kSelect: return run(true, [&] { return select(c.text); });
    case Kind::kDelete:
      return run(false, [&] {
        std::lock_guard lock(mutex_);
        library_.remove(c.text);  // refuses a missing or the active path
        return "deleted " + escaped(c.text);
      });
    case Kind::kImport: return run(false, [&] { return import(c.text); });
  }
  return {false, "unknown path command", false};
}

CommandOutcome PathServerCore::run(bool active_changes, const std::function<std::string()>& action) {
  try {
    return {true, action(), active_changes};
  } catch (const std::exception& e) {
    return {false, e.what(), false};
  }
}

std::string PathServerCore::start_recording(const std::string& name) {
  std::lock_guard lock(mutex_);
  if (recorder_.recording()) throw PathError("already recording '" + escaped(recorder_.name()) + "'");
  recorder_.start(name);
  return "recording '" + escaped(name) + "'";
}

std::string PathServerCore::stop_recording() {
  Recorder::Result r;
  {
    std::lock_guard lock(mutex_);
    if (!recorder_.recording()) throw PathError("not recording");
    r = recorder_.stop();  // throws with the reason (gaps, nothing recorded, too long)
  }
  // Fitting takes a while: outside the lock, so the state listener is not held up.
  const auto fitted = Path::fit(r.demonstration, options_.fit);  // throws with the reason
  const nlohmann::json fit{{"resample_step", options_.fit.resample_step},
                           {"smoothing_length", options_.fit.smoothing_length},
                           {"table_step", options_.fit.table_step},
                           {"lost_states", r.lost}};
  std::lock_guard lock(mutex_);
  const auto id = library_.add(fitted, r.name, &r.demonstration, fit);
  return "recorded " + id + ": " + std::to_string(r.demonstration.size()) + " samples, " +
         std::to_string(fitted.length()) + " m (select it with vfctl path select " + id + ")";
}

std::string PathServerCore::select(const std::string& id) {
  std::lock_guard lock(mutex_);
  if (!id.empty()) library_.load(id);  // refuses a missing or unreadable path first
  const auto a = library_.select(id);
  return id.empty() ? "no active path" : "selected " + escaped(id) + " v" + std::to_string(a.version);
}

std::string PathServerCore::import(const std::string& text) {
  // The command carries the file's contents (at most kMaxPathFileBytes): parsed and
  // validated in memory (no temporary file) and outside the lock, so a large file never
  // holds up the recording listener; only the write to the library takes it.
  const auto p = parse_imported_path(text, "the imported path (" + std::to_string(text.size()) + " bytes)",
                                     "imported path");
  std::lock_guard lock(mutex_);
  return "imported " + library_.add(p.path, p.name, nullptr, p.fit);
}

ActivePath PathServerCore::active() const {
  std::lock_guard lock(mutex_);
  const auto a = library_.active();
  ActivePath out;
  out.id = a.id;
  out.version = a.version;
  if (a.id.empty()) return out;
  try {
    out.path = library_.load(a.id);
    out.name = library_.record(a.id).name;
  } catch (const std::exception& e) {
    out.path.reset();
    out.error = e.what();
  }
  return out;
}

LibraryIndex PathServerCore::index() const {
  std::lock_guard lock(mutex_);
  return {library_.active().id, library_.active().version, recorder_.recording(), library_.list()};
}

std::string PathServerCore::status() const {
  std::lock_guard lock(mutex_);
  if (recorder_.recording()) return "recording '" + escaped(recorder_.name()) + "', " + std::to_string(recorder_.size()) + " samples";
  const auto a = library_.active();
  return a.id.empty() ? "no active path" : "active " + a.id + " v" + std::to_string(a.version);
}

}  // namespace avf::path
