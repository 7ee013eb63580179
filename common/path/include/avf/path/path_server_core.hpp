// path-server's core without DDS (paper Sec. II-A; issue 6): kinesthetic teaching
// (Recorder), fitting (Path::fit), the library on disk (Library) and the active path,
// behind the commands the console sends. The service converts messages, publishes what
// active() and index() return, and answers every command with its CommandOutcome.
//
// Thread safety: every method may be called from any thread (the robot-state, pedal
// and command listeners and the main thread); one mutex guards the recorder and the
// library. Fitting runs outside it, so a long fit never stalls the recording listener.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "avf/path/library.hpp"
#include "avf/path/recorder.hpp"

namespace avf::path {

struct PathServerOptions {
  std::filesystem::path library_dir = "paths";
  std::filesystem::path default_task;  // added and selected when no path is active ("" none)
  bool teach_with_pedal = false;       // the pedal held records a demonstration
  FitOptions fit;
  std::size_t max_samples = 600'000;   // longest recording accepted [samples]
  double max_lost_fraction = 0.01;     // more lost robot states refuse the recording
};

struct LibraryCommand {
  enum class Kind { kRecordStart, kRecordStop, kSelect, kDelete, kImport };
  Kind kind = Kind::kRecordStart;
  std::string text;  // record start: the name ("" -> "demonstration"); select/delete: the id; import: the file's JSON
};

struct CommandOutcome {
  bool ok = false;
  std::string message;          // what a person reads: the result or the reason of the refusal
  bool active_changed = false;  // a new selection: publish active() (before the index)
};

// The active path as the Path topic carries it.
struct ActivePath {
  std::string id;               // "" none
  std::uint32_t version = 0;
  std::string name;
  std::optional<Path> path;     // loaded from the library; nullopt if none or unreadable
  std::string error;            // why the active path could not be loaded ("" if it could)
};

struct LibraryIndex {
  std::string active_id;
  std::uint32_t active_version = 0;
  bool recording = false;
  std::vector<PathRecord> entries;
};

class PathServerCore {
 public:
  // Opens (creates) the library directory; throws PathError if it cannot.
  explicit PathServerCore(PathServerOptions options);

  // Library files that did not parse (reported once at start).
  const std::vector<std::string>& broken() const { return library_.broken(); }

  // When no path is active and a default task is configured: adds the task's path and
  // selects it. nullopt when there was nothing to do; else the outcome (a failure is
  // reported, never thrown: the server runs without a path).
  std::optional<CommandOutcome> add_default_task_if_idle();

  // One robot state (robot-state listener): recorded while a recording runs.
  void add_state(std::uint64_t seq, double t, const Eigen::Vector3d& tip, const Eigen::Vector3d& axis);

  // The pedal (teach_with_pedal): pressed starts a recording, released stops and fits
  // it. nullopt when it changes nothing (feature off, or already in that state).
  std::optional<CommandOutcome> on_pedal(bool pressed);

  // A console command; never throws (a refusal is an outcome with ok false).
  CommandOutcome handle(const LibraryCommand& command);

  ActivePath active() const;
  LibraryIndex index() const;
  // Whether a demonstration is being recorded (index().recording, without the entries).
  bool recording() const;
  // "recording 'name', N samples", "active <id> vN" or "no active path".
  std::string status() const;

 private:
  std::string start_recording(const std::string& name);
  std::string stop_recording();
  std::string select(const std::string& id);
  std::string import(const std::string& text);
  CommandOutcome run(bool active_changes, const std::function<std::string()>& action);

  PathServerOptions options_;
  mutable std::mutex mutex_;
  Library library_;
  Recorder recorder_;
};

}  // namespace avf::path
