// vfctl export: a session database of experiment-logger as CSV files, offline (no DDS).
#pragma once

#include <string>
#include <vector>

namespace avf::vfctl {

// vfctl export SESSION --csv DIR [--sessions-dir DIR]
// Exit 0 on success, 1 for a missing or unreadable database, 2 for bad arguments.
int export_session(const std::vector<std::string>& args);

}  // namespace avf::vfctl
