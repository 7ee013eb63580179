#include "avf/core/resource_check.hpp"

#include <unistd.h>

#include <system_error>

namespace avf::config {

namespace {

bool may_write_into(const std::filesystem::path& dir) {
  return ::access(dir.c_str(), W_OK | X_OK) == 0;
}

}  // namespace

std::optional<std::string> writable_directory_problem(const std::filesystem::path& dir) {
  const std::filesystem::path target = dir.empty() ? std::filesystem::path(".") : dir;
  std::error_code ec;
  std::filesystem::path probe = std::filesystem::absolute(target, ec);
  if (ec) return target.string() + ": " + ec.message();
  // The nearest existing ancestor decides: the directory itself, or the one it would be
  // created in.
  bool is_target = true;
  while (!std::filesystem::exists(std::filesystem::symlink_status(probe, ec))) {
    if (!probe.has_relative_path()) return target.string() + ": no existing directory above it";
    probe = probe.parent_path();
    is_target = false;
  }
  if (!std::filesystem::is_directory(probe, ec)) {
    return is_target ? target.string() + " is not a directory"
                     : "cannot create " + target.string() + ": " + probe.string() + " is not a directory";
  }
  if (!may_write_into(probe)) {
    return is_target ? "directory " + target.string() + " is not writable by this user"
                     : "cannot create " + target.string() + ": " + probe.string() + " is not writable by this user";
  }
  return std::nullopt;
}

std::optional<std::string> writable_file_problem(const std::filesystem::path& file) {
  if (file.empty()) return "no file named";
  std::error_code ec;
  const auto st = std::filesystem::status(file, ec);
  if (std::filesystem::exists(st)) {
    if (!std::filesystem::is_regular_file(st)) return file.string() + " is not a regular file";
    if (::access(file.c_str(), R_OK | W_OK) != 0) return file.string() + " is not readable and writable by this user";
    return std::nullopt;
  }
  const auto parent = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  if (auto problem = writable_directory_problem(parent)) return "cannot write " + file.string() + ": " + *problem;
  return std::nullopt;
}

}  // namespace avf::config
