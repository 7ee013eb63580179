// vfctl path: path-server's library over DDS (list, select, delete, import, record) and
// the offline fit of a demonstration.
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>
#include <tuple>

#include "avf/core/escape.hpp"
#include "avf/path/library.hpp"
#include "console.hpp"
#include "offline.hpp"

namespace avf::vfctl {
namespace {


int run_list(Console& console) {
  int rc = kExitFailure;
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  dds::Reader<msg::PathLibraryIndex> reader(console.participant(), [&](const msg::PathLibraryIndex& idx,
                                                                       const auto&) {
    std::lock_guard lock(m);
    if (done) return;
    std::cout << std::left << std::setw(2) << "" << std::setw(44) << "ID" << std::setw(10) << "LENGTH[m]"
              << "NAME\n";
    for (const auto& e : idx.entries()) {
      const bool active = e.path_id() == idx.active_id();
      std::ostringstream len;
      len << std::fixed << std::setprecision(4) << e.length();
      std::cout << std::left << std::setw(2) << (active ? "*" : "") << std::setw(44) << e.path_id()
                << std::setw(10) << len.str() << e.name() << (e.has_demonstration() ? "" : " (no demonstration)")
                << "\n";
    }
    std::cout << idx.entries().size() << " paths; active: "
              << (idx.active_id().size() ? idx.active_id().to_string() + " v" + std::to_string(idx.active_version())
                                         : "none")
              << (idx.recording() ? "; recording" : "") << "\n";
    done = true;
    rc = kExitOk;
    cv.notify_all();
  });
  std::unique_lock lock(m);
  if (!cv.wait_for(lock, std::chrono::seconds(5), [&] { return done; })) {
    std::cerr << "vfctl path list: no path-server answered\n";
  }
  return rc;
}

msg::SessionCommand to_path_server(msg::CommandKind kind, const std::string& text = {}) {
  msg::SessionCommand c;
  c.target("path-server");
  c.kind(kind);
  c.text(text);
  return c;
}

// The file's contents go to path-server in the command (idl/Session.idl: text is
// unbounded; both ends bound it at path::kMaxPathFileBytes, 16 MiB). The file is checked
// here first, so a wrong file is refused at once and nothing is sent.
int run_import(Console& console, const std::string& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (!ec && size > path::kMaxPathFileBytes) {
    std::cerr << "vfctl path import: " << escaped(file, 240) << " has " << size << " bytes, more than the "
              << path::kMaxPathFileBytes << " bytes (16 MiB) a path file may have; nothing was sent\n";
    return kExitFailure;
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::cerr << "vfctl path import: cannot read " << escaped(file, 240) << "\n";
    return kExitFailure;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  try {
    // The checks path-server makes (size, JSON, a valid path), before anything is sent.
    auto j = path::parse_path_json(text, file);
    path::Path::from_json(j);
    auto& meta = j["metadata"];  // null if absent
    if (!meta.is_null() && !meta.is_object()) throw path::PathError(escaped(file, 240) + ": metadata must be an object");
    // Without a name in the file, the library names it after the file, not "imported path".
    if (!meta.contains("name")) {
      meta["name"] = std::filesystem::path(file).stem().string();
      text = j.dump(1);  // doubles round-trip exactly: the path is bitwise the same
    }
  } catch (const path::PathError& e) {
    std::cerr << "vfctl path import: " << e.what() << "; nothing was sent\n";
    return kExitFailure;
  }
  return send_command(console, to_path_server(msg::COMMAND_PATH_IMPORT, text), 30.0);
}

struct RecordOptions {
  std::string action;  // start | stop
  std::string name;
};

// A length option of the fit: metres, > 0.
const CLI::Validator kLength(
    [](std::string& text) -> std::string {
      const auto v = parse_seconds(text);  // the same number syntax, finite and >= 0
      return v && *v > 0 ? "" : "takes a length in metres > 0 (got '" + text + "')";
    },
    "M");

}  // namespace

void add_path(CLI::App& app, Command& chosen) {
  auto* path = app.add_subcommand("path", "path-server's library: list, select, delete, import, record; fit (offline)");
  path->require_subcommand(1);

  auto* list = path->add_subcommand("list", "Lists the library's paths (* marks the active one)");
  list->callback([&chosen] { chosen = run_list; });

  for (const auto& [verb, kind, what] :
       {std::tuple{"select", msg::COMMAND_PATH_SELECT, "Makes path ID the active path"},
        std::tuple{"delete", msg::COMMAND_PATH_DELETE, "Deletes path ID from the library"}}) {
    auto id = std::make_shared<std::string>();
    auto* sub = path->add_subcommand(verb, what);
    sub->add_option("ID", *id, "path id (vfctl path list)")->required();
    const msg::CommandKind k = kind;
    on_chosen(sub, chosen, id, [k](Console& console, const std::string& path_id) {
      return send_command(console, to_path_server(k, path_id));
    });
  }

  auto file = std::make_shared<std::string>();
  auto* import = path->add_subcommand("import", "Adds a path file (PATH.json, at most 16 MiB) to the library");
  import->add_option("FILE", *file, "path file")->required();
  on_chosen(import, chosen, file, run_import);

  auto rec = std::make_shared<RecordOptions>();
  auto* record = path->add_subcommand("record", "Starts or stops recording a demonstration; stop fits it");
  record->add_option("ACTION", rec->action, "start or stop")->required()->check(one_of({"start", "stop"}));
  record->add_option("--name", rec->name, "name of the recorded path");
  on_chosen(record, chosen, rec, [](Console& console, const RecordOptions& r) {
    const auto kind = r.action == "start" ? msg::COMMAND_PATH_RECORD_START : msg::COMMAND_PATH_RECORD_STOP;
    return send_command(console, to_path_server(kind, r.name), 30.0);
  });

  auto fit = std::make_shared<PathFitOptions>();
  auto* fit_cmd = path->add_subcommand(
      "fit", "Fits a path to a demonstration, offline");
  fit_cmd->footer("DEMO.csv columns: t,x,y,z,ax,ay,az (s, m, tool axis). docs/fixture.md.");
  fit_cmd->add_option("DEMO.csv", fit->demo_file, "the demonstration")->required();
  fit_cmd->add_option("-o", fit->out_file, "the fitted path (JSON)")->required()->type_name("PATH.json");
  fit_cmd->add_option("--name", fit->name, "path name (default: the file's stem)");
  fit_cmd->add_flag("--closed", fit->fit.closed, "a closed curve (s wraps)");
  fit_cmd->add_option("--resample-step", fit->fit.resample_step, "spatial resampling step [m]")
      ->check(kLength)->capture_default_str();
  fit_cmd->add_option("--smoothing", fit->fit.smoothing_length, "control-point spacing of the fit [m]")
      ->check(kLength)->capture_default_str();
  fit_cmd->add_option("--table-step", fit->fit.table_step, "arc-length step of the lookup table [m]")
      ->check(kLength)->capture_default_str();
  on_chosen(fit_cmd, chosen, fit, [](Console&, const PathFitOptions& o) { return path_fit(o); });
}

}  // namespace avf::vfctl
