// The path library on disk (issue 6): one file per path in a directory, written
// atomically, with the raw demonstration kept beside it so a path can be refitted.
//
//   DIR/<id>.path.json   the fitted path (Path::to_json) plus "metadata"
//   DIR/<id>.demo.csv    the demonstration it came from (t,x,y,z,ax,ay,az), if any
//   DIR/active.json      {"id": ..., "version": N}: the active path and its version
//
// Every write goes to a temporary file in DIR, is flushed to disk, and is renamed over
// the target, so a crash mid-write leaves the previous state intact; temporary files
// left by a crash are ignored (and removed on the next open).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "avf/path/path.hpp"

namespace avf::path {

struct PathRecord {
  std::string id;
  std::string name;
  std::string created;       // ISO 8601, UTC
  double length = 0;         // [m]
  bool has_demonstration = false;
};

class Library {
 public:
  // Opens (creates) the directory. Files that do not parse are listed in broken(),
  // never loaded, never deleted.
  explicit Library(std::filesystem::path dir);

  std::vector<PathRecord> list() const;
  const std::vector<std::string>& broken() const { return broken_; }
  bool contains(const std::string& id) const;

  // Stores a path (and its demonstration); returns the new id (a slug of the name plus
  // a time stamp, unique in the library). `fit` is recorded in the metadata.
  std::string add(const Path& path, const std::string& name,
                  const std::vector<DemoSample>* demonstration, const nlohmann::json& fit);
  // Imports a path file (validated by Path::from_json); returns its new id.
  std::string import_file(const std::filesystem::path& file);
  Path load(const std::string& id) const;  // throws PathError
  PathRecord record(const std::string& id) const;
  void remove(const std::string& id);      // throws PathError if absent or active

  struct Active {
    std::string id;              // "" if none
    std::uint32_t version = 0;   // increases on every selection, survives restarts
  };
  Active active() const { return active_; }
  // Makes `id` active with version + 1 ("" clears it, also + 1); persisted.
  Active select(const std::string& id);

  // Test hook: called with (file, bytes written so far) during each write, so a test
  // can kill the process mid-write.
  static void set_write_hook(std::function<void(const std::filesystem::path&, std::size_t)> hook);

 private:
  void scan();
  std::filesystem::path path_file(const std::string& id) const;
  std::filesystem::path demo_file(const std::string& id) const;

  std::filesystem::path dir_;
  std::vector<PathRecord> records_;
  std::vector<std::string> broken_;
  Active active_;
};

// Writes `text` to `file` atomically (temporary file in the same directory, fsync,
// rename, fsync of the directory). Throws PathError on failure.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

// A demonstration as CSV (t,x,y,z,ax,ay,az) and back (throws PathError with the line).
std::string demonstration_to_csv(const std::vector<DemoSample>& demo);
std::vector<DemoSample> demonstration_from_csv(const std::filesystem::path& file);

}  // namespace avf::path
