// libFuzzer target: the path library's index (common/path/library.hpp): what path-server
// reads at start from its directory, a path file and active.json, possibly damaged.
//
// Input: [fuzz.path.json] NUL [active.json]; without a NUL the whole input is the path
// file and there is no active.json (JSON text never holds a raw NUL, so the split is
// unambiguous). Seeds (corpus/path_library/): the path_json seeds with an active.json
// naming them.
//
// Properties (library.hpp): opening never throws for damaged files (they go to
// broken()); every listed path loads; the active id is empty or listed; selecting the
// active path again persists and the version read back by a new Library is the next one
// ("increases on every selection, survives restarts"), or, at Library::kMaxVersion, is
// refused and changes nothing.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "avf/path/library.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  const fs::path dir = avf::fuzz::scratch_dir() / "library";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  const auto [path_text, active_text] =
      avf::fuzz::split_at(std::span<const std::uint8_t>(data, size), std::string_view("\0", 1));
  avf::fuzz::write_file(dir / "fuzz.path.json", path_text);
  if (path_text.size() < size) avf::fuzz::write_file(dir / "active.json", active_text);

  avf::path::Library lib(dir);
  for (const auto& b : lib.broken()) avf::fuzz::check_message(b);
  for (const auto& r : lib.list()) {
    const auto p = lib.load(r.id);  // listed: must load
    AVF_FUZZ_CHECK(p.length() == r.length, "the listed length differs from the loaded path's");
  }
  const auto active = lib.active();
  AVF_FUZZ_CHECK(active.id.empty() || lib.contains(active.id), "the active id is not in the library");
  if (!active.id.empty() && active.version == avf::path::Library::kMaxVersion) {
    // The last version: a selection is refused (never wraps), and changes nothing.
    bool refused = false;
    try {
      lib.select(active.id);
    } catch (const avf::path::PathError& e) {
      avf::fuzz::check_message(e.what());
      refused = true;
    }
    AVF_FUZZ_CHECK(refused, "a selection past Library::kMaxVersion was not refused");
    AVF_FUZZ_CHECK(lib.active().version == active.version, "a refused selection changed the version");
  } else if (!active.id.empty()) {
    const auto next = lib.select(active.id);
    AVF_FUZZ_CHECK(next.version > active.version,
                   "selecting again gave version " + std::to_string(next.version) + " after " +
                       std::to_string(active.version));
    const avf::path::Library reopened(dir);
    AVF_FUZZ_CHECK(reopened.active().id == active.id && reopened.active().version == next.version,
                   "the selection did not survive a restart");
  }
  return 0;
}
