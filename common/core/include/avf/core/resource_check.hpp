// Checks of what a configuration names, shared by `--check-config` and the real start of
// every service (dds::run_service runs a service's check_resources() for both): a
// directory a service writes into, a file it must read. Each answers with the reason a
// person can act on, or nothing when the resource is usable. No side effects: a check
// creates nothing.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace avf::config {

// A directory the service writes into and creates when missing: usable when it exists as
// a directory this process may write and enter, or when it is missing and its nearest
// existing ancestor is such a directory (so the service can create it).
std::optional<std::string> writable_directory_problem(const std::filesystem::path& dir);

// A file the service writes (a state file): its directory must pass
// writable_directory_problem, and the file, when it exists, must be a regular file this
// process may read and write.
std::optional<std::string> writable_file_problem(const std::filesystem::path& file);

}  // namespace avf::config
