// Conversion between the path library's Path and the avf::msg::Path message.
#pragma once

#include "avf/dds/types.hpp"
#include "avf/path/path.hpp"

namespace avf::dds {

// Fills `out` (spline, u(s), sampled table) from `path`; id, name, version and stamp
// are the caller's. Throws path::PathError if the path does not fit the message bounds.
void path_to_msg(const path::Path& path, msg::Path& out);

// Rebuilds a Path from the message's sampled table; validates it (sizes, finiteness,
// frames, spacing) and throws path::PathError with the reason.
path::Path path_from_msg(const msg::Path& in);

}  // namespace avf::dds
