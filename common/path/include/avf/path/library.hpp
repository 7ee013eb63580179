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
#include <string_view>
#include <vector>

#include "avf/path/path.hpp"

namespace avf::path {

// A path file's contents, parsed and validated (Path::from_json), ready for Library::add.
struct ImportedPath {
  Path path;
  std::string name;    // metadata.name, else the fallback given
  nlohmann::json fit;  // metadata.fit, plus "imported_from": the source
};
// Throws PathError (size over kMaxPathFileBytes, not JSON, not a valid path file).
ImportedPath parse_imported_path(std::string_view text, const std::string& source, const std::string& fallback_name);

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
  // Imports a path file (validated by Path::from_json; at most kMaxPathFileBytes);
  // returns its new id. The name is the file's metadata.name, else its stem.
  std::string import_file(const std::filesystem::path& file);
  // The same for a path file's contents (path-server's import command carries them):
  // `source` names it in messages and in the metadata ("imported_from"); the name is the
  // text's metadata.name, else "imported path". Throws PathError.
  std::string import_text(std::string_view text, const std::string& source);
  Path load(const std::string& id) const;  // throws PathError
  PathRecord record(const std::string& id) const;
  void remove(const std::string& id);      // throws PathError if absent or active

  struct Active {
    std::string id;              // "" if none
    std::uint32_t version = 0;   // increases on every selection, survives restarts
  };
  Active active() const { return active_; }
  // The largest version: active.json holding another value (or not an integer) is a
  // broken file; a selection past it is refused (never wraps to 0, "no path").
  static constexpr std::uint32_t kMaxVersion = 0xFFFFFFFEu;
  // Makes `id` active with version + 1 ("" clears it, also + 1); persisted. Throws
  // PathError past kMaxVersion.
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

// The largest path file read, loaded or imported (over DDS too: vfctl path import):
// 16 MiB, about 10 m of path at the default 0.2 mm table step (~300 bytes per table
// sample written with dump(1)); a task path of 0.3 m is about 450 KB. A larger file is
// refused before it is read, so a wrong file costs neither time nor memory.
inline constexpr std::size_t kMaxPathFileBytes = std::size_t{16} << 20;

// A path file's JSON from its text (at most kMaxPathFileBytes): throws PathError naming
// `source` and, for a syntax error, its line and column; input is never quoted raw.
nlohmann::json parse_path_json(std::string_view text, const std::string& source);
// Reads `file` (refused unread if larger than kMaxPathFileBytes) and parses it.
nlohmann::json read_path_json(const std::filesystem::path& file);

// Writes `text` to `file` atomically (temporary file in the same directory, fsync,
// rename, fsync of the directory). Throws PathError on failure.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

// A demonstration as CSV (t,x,y,z,ax,ay,az) and back (throws PathError with the line).
std::string demonstration_to_csv(const std::vector<DemoSample>& demo);
std::vector<DemoSample> demonstration_from_csv(const std::filesystem::path& file);

}  // namespace avf::path
