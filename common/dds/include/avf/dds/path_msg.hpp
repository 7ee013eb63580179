// Conversion between the path library's Path and the avf::msg::Path message, and the
// converters of path-server's topics (Path, PathLibraryIndex, its SessionCommands).
#pragma once

#include <optional>
#include <string>

#include "avf/dds/types.hpp"
#include "avf/path/path.hpp"
#include "avf/path/path_server_core.hpp"

namespace avf::dds {

// Fills `out` (spline, u(s), sampled table) from `path`; id, name, version and stamp
// are the caller's. Throws path::PathError if the path does not fit the message bounds.
void path_to_msg(const path::Path& path, msg::Path& out);

// Rebuilds a Path from the message's sampled table; validates it (sizes, finiteness,
// frames, spacing) and throws path::PathError with the reason.
path::Path path_from_msg(const msg::Path& in);

// The latched Path sample of path-server's active path, stamped now. An active path
// that could not be loaded or does not fit the message gives a sample with the version
// only (no stamp, no path) and returns false with the reason in `error`.
bool active_path_to_msg(const path::ActivePath& active, msg::Path& out, std::string& error);

// The library index (at most 256 entries; names cut to their field), stamped now.
void index_to_msg(const path::LibraryIndex& index, msg::PathLibraryIndex& out);

// The path commands (record start/stop, select, delete, import); nullopt for others.
std::optional<path::LibraryCommand> library_command_from_msg(const msg::SessionCommand& c);

}  // namespace avf::dds
