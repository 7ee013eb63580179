#include "status_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>

namespace avf::supervisor {

std::string_view to_string(ProcessState state) {
  switch (state) {
    case ProcessState::kPending:
      return "pending";
    case ProcessState::kRunning:
      return "running";
    case ProcessState::kBackoff:
      return "backoff";
    case ProcessState::kStopped:
      return "stopped";
    case ProcessState::kFailed:
      return "failed";
  }
  return "?";
}

std::string render_status(pid_t supervisor_pid, std::string_view supervisor_state,
                          const std::vector<ProcessStatus>& processes) {
  // ordered_json: keys in the order written, so a person reading the file sees the name first.
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& process : processes) {
    list.push_back({{"name", process.name},
                    {"pid", process.pid},
                    {"state", to_string(process.state)},
                    {"restarts", process.restarts},
                    {"last_exit", process.last_exit},
                    {"backoff_ms", process.backoff_ms},
                    {"last_cpu_user_s", process.last_cpu_user_s},
                    {"last_cpu_system_s", process.last_cpu_system_s}});
  }
  const nlohmann::ordered_json document{{"supervisor_pid", supervisor_pid},
                                        {"supervisor_state", supervisor_state},
                                        {"processes", std::move(list)}};
  return document.dump(2) + "\n";
}

std::string write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  const std::string tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot create " + tmp + ": " + std::strerror(errno);
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string error = "cannot write " + tmp + ": " + std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      return error;
    }
    written += static_cast<std::size_t>(n);
  }
  // No fsync: the file describes the live system and is worthless after a power cut,
  // while an fsync per process exit would stall the event loop on a slow disk.
  if (::close(fd) != 0) {
    const std::string error = "cannot close " + tmp + ": " + std::strerror(errno);
    ::unlink(tmp.c_str());
    return error;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string error =
        "cannot rename " + tmp + " to " + path.string() + ": " + std::strerror(errno);
    ::unlink(tmp.c_str());
    return error;
  }
  return {};
}

}  // namespace avf::supervisor
