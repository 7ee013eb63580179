// vfctl export: a session database of experiment-logger as CSV files, offline (no DDS).
// Exit 0 on success, 1 for a missing or unreadable database, 2 for bad arguments.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "avf/logger/csv_export.hpp"
#include "console.hpp"

#ifndef AVF_DEFAULT_SESSIONS_DIRS
#define AVF_DEFAULT_SESSIONS_DIRS ""
#endif

namespace avf::vfctl {

namespace fs = std::filesystem;

namespace {

struct ExportOptions {
  std::string session;
  fs::path out_dir, sessions_dir;
};

int export_session(const ExportOptions& o) {
  const auto& session = o.session;
  const auto& sessions_dir = o.sessions_dir;
  const auto& out_dir = o.out_dir;
  // SESSION: a database file, else an id in the sessions directory.
  fs::path database = session;
  std::vector<fs::path> tried;
  if (!fs::is_regular_file(database)) {
    std::vector<fs::path> dirs;
    if (!sessions_dir.empty()) {
      dirs.push_back(sessions_dir);
    } else {
      if (const char* env = std::getenv("AVF_SESSIONS_DIR"); env && *env) dirs.emplace_back(env);
      std::stringstream ss(AVF_DEFAULT_SESSIONS_DIRS);
      std::string d;
      while (std::getline(ss, d, ':')) if (!d.empty()) dirs.emplace_back(d);
    }
    database.clear();
    for (const auto& d : dirs) {
      for (const auto& name : {session + ".sqlite", session}) {
        tried.push_back(d / name);
        if (database.empty() && fs::is_regular_file(d / name)) database = d / name;
      }
    }
    if (database.empty()) {
      std::cerr << "vfctl export: no session database '" << session << "' (looked for";
      for (const auto& t : tried) std::cerr << " " << t.string();
      std::cerr << ")\n";
      return kExitFailure;
    }
  }
  try {
    const auto counts = avf::logger::export_csv(database, out_dir);
    std::size_t total = 0;
    for (const auto& [table, rows] : counts) {
      std::cout << table << ".csv " << rows << " rows\n";
      total += rows;
    }
    std::cout << "exported " << database.string() << ": " << counts.size() << " tables, " << total
              << " rows to " << out_dir.string() << "\n";
    return kExitOk;
  } catch (const avf::logger::ExportError& e) {
    std::cerr << "vfctl export: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace

void add_export(CLI::App& app, Command& chosen) {
  auto o = std::make_shared<ExportOptions>();
  auto* sub = app.add_subcommand("export", "Writes a session database as CSV files (one per table), offline");
  sub->footer("SESSION is a database file or a session id looked up in --sessions-dir, else\n"
              "AVF_SESSIONS_DIR, else var/sessions.");
  sub->add_option("SESSION", o->session, "database file or session id")->required();
  sub->add_option("--csv", o->out_dir, "output directory")->required()->type_name("DIR");
  sub->add_option("--sessions-dir", o->sessions_dir, "where session ids are looked up")->type_name("DIR");
  on_chosen(sub, chosen, o, [](Console&, const ExportOptions& opts) { return export_session(opts); });
}

}  // namespace avf::vfctl
