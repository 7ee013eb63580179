// avf-supervisor: runs the processes of a launch file on a machine without systemd
// (development, CI, simulation) with per-process restart. docs/supervision.md.
//
// Exit codes: 0 stopped by a signal, or every process ended cleanly; 1 a process ended
// for good with a failure, or a setup error; 2 bad command line or launch file.

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

#include "launch_file.hpp"
#include "supervisor.hpp"

#ifndef AVF_DEFAULT_CONFIG_DIR
#error "AVF_DEFAULT_CONFIG_DIR must be defined by the build (AVF_CONFIG_INSTALL_DIR)"
#endif

namespace {

namespace fs = std::filesystem;
using avf::supervisor::LaunchContext;

constexpr int kExitUsage = 2;

void print_usage(std::ostream& out) {
  out << "usage: avf-supervisor --launch FILE [--bin-dir DIR] [--config-dir DIR]\n"
         "                      [--log-dir DIR] [--status-file PATH] [--log-level LEVEL]\n"
         "                      [--check]\n"
         "\n"
         "  --launch FILE       launch file (JSON) listing the processes to run\n"
         "  --bin-dir DIR       where bare executable names are looked up before PATH, and\n"
         "                      the value of {bin_dir} (default: this program's directory)\n"
         "  --config-dir DIR    the value of {config_dir} (default: " AVF_DEFAULT_CONFIG_DIR
         ")\n"
         "  --log-dir DIR       write each process's output to DIR/<name>.log instead of\n"
         "                      this program's stderr\n"
         "  --status-file PATH  keep a JSON status of every process at PATH\n"
         "  --log-level LEVEL   trace, debug, info (default), warn, error\n"
         "  --check             validate the launch file, print the plan, exit\n"
         "\n"
         "SIGTERM, SIGINT or SIGHUP stops every process (SIGTERM, then SIGKILL after the\n"
         "launch file's stop_timeout_ms) and exits 0. See docs/supervision.md.\n";
}

struct Arguments {
  std::string launch;
  std::optional<std::string> bin_dir;
  std::optional<std::string> config_dir;
  std::string log_dir;
  std::string status_file;
  std::string log_level = "info";
  bool check = false;
};

// Returns std::nullopt after printing the problem.
std::optional<Arguments> parse_arguments(int argc, char** argv) {
  Arguments args;
  for (int i = 1; i < argc; ++i) {
    std::string_view arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      print_usage(std::cout);
      std::exit(0);
    }
    if (arg == "--check") {
      args.check = true;
      continue;
    }
    std::string_view name = arg;
    std::optional<std::string> value;
    if (const auto eq = arg.find('='); arg.rfind("--", 0) == 0 && eq != std::string_view::npos) {
      name = arg.substr(0, eq);
      value = std::string(arg.substr(eq + 1));
    }
    std::string* target = nullptr;
    std::optional<std::string>* optional_target = nullptr;
    if (name == "--launch")
      target = &args.launch;
    else if (name == "--log-dir")
      target = &args.log_dir;
    else if (name == "--status-file")
      target = &args.status_file;
    else if (name == "--log-level")
      target = &args.log_level;
    else if (name == "--bin-dir")
      optional_target = &args.bin_dir;
    else if (name == "--config-dir")
      optional_target = &args.config_dir;
    else {
      std::cerr << "avf-supervisor: unknown argument '" << arg << "'\n";
      print_usage(std::cerr);
      return std::nullopt;
    }
    if (!value) {
      if (i + 1 >= argc) {
        std::cerr << "avf-supervisor: " << name << " needs a value\n";
        return std::nullopt;
      }
      value = argv[++i];
    }
    if (value->empty()) {
      std::cerr << "avf-supervisor: " << name << " must not be empty\n";
      return std::nullopt;
    }
    if (target != nullptr)
      *target = *value;
    else
      *optional_target = *value;
  }
  if (args.launch.empty()) {
    std::cerr << "avf-supervisor: --launch FILE is required\n";
    print_usage(std::cerr);
    return std::nullopt;
  }
  return args;
}

std::string own_directory() {
  std::error_code error;
  const auto self = fs::read_symlink("/proc/self/exe", error);
  return error ? std::string(".") : self.parent_path().string();
}

// An absolute, normalised directory path, or "" (after printing why) if it is not a
// directory.
std::string directory_argument(const std::string& option, const std::string& value) {
  std::error_code error;
  if (!fs::is_directory(value, error)) {
    std::cerr << "avf-supervisor: " << option << " " << value << ": not a directory\n";
    return {};
  }
  return fs::absolute(value).lexically_normal().string();
}

}  // namespace

int main(int argc, char** argv) {
  const auto args = parse_arguments(argc, argv);
  if (!args) return kExitUsage;

  auto logger = spdlog::stderr_color_mt("avf-supervisor");
  logger->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [avf-supervisor] [%^%l%$] %v");
  spdlog::set_default_logger(logger);
  const auto level = spdlog::level::from_str(args->log_level);
  if (level == spdlog::level::off && args->log_level != "off") {
    std::cerr << "avf-supervisor: --log-level " << args->log_level << ": unknown level\n";
    return kExitUsage;
  }
  spdlog::set_level(level);

  LaunchContext context;
  if (args->bin_dir) {
    context.bin_dir = directory_argument("--bin-dir", *args->bin_dir);
    if (context.bin_dir.empty()) return kExitUsage;
  } else {
    context.bin_dir = own_directory();
  }
  if (args->config_dir) {
    context.config_dir = directory_argument("--config-dir", *args->config_dir);
    if (context.config_dir.empty()) return kExitUsage;
  } else {
    context.config_dir = AVF_DEFAULT_CONFIG_DIR;
  }
  const char* path = std::getenv("PATH");
  context.path_env = path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin";

  const auto loaded = avf::supervisor::load_launch_file(args->launch, context);
  if (!loaded.spec) {
    std::cerr << "avf-supervisor: invalid launch file, nothing started:\n";
    for (const auto& problem : loaded.problems) std::cerr << "  " << problem << "\n";
    return kExitUsage;
  }
  const auto& spec = *loaded.spec;

  if (args->check) {
    std::cout << args->launch << ": " << spec.processes.size() << " processes\n";
    for (const auto& process : spec.processes) {
      std::cout << "  " << process.name << " [" << avf::supervisor::to_string(process.restart)
                << ", start delay " << process.start_delay.count()
                << " ms]: " << process.resolved_executable.string();
      for (const auto& arg : process.args) std::cout << " " << arg;
      std::cout << "\n";
    }
    return 0;
  }

  avf::supervisor::SupervisorOptions options;
  if (!args->log_dir.empty()) {
    std::error_code error;
    fs::create_directories(args->log_dir, error);
    if (error || !fs::is_directory(args->log_dir)) {
      std::cerr << "avf-supervisor: --log-dir " << args->log_dir
                << ": cannot create: " << error.message() << "\n";
      return kExitUsage;
    }
    options.log_dir = fs::absolute(args->log_dir);
  }
  if (!args->status_file.empty()) options.status_file = fs::absolute(args->status_file);
  if (spec.fastdds_shm_clean) {
    if (const auto tool = avf::supervisor::find_executable("fastdds", "", context.path_env)) {
      options.fastdds_tool = *tool;
    }
  }

  avf::supervisor::Supervisor supervisor(*loaded.spec, std::move(options));
  return supervisor.run();
}
