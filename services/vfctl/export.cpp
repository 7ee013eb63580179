#include "export.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "avf/logger/csv_export.hpp"

#ifndef AVF_DEFAULT_SESSIONS_DIRS
#define AVF_DEFAULT_SESSIONS_DIRS ""
#endif

namespace avf::vfctl {

namespace fs = std::filesystem;

int export_session(const std::vector<std::string>& args) {
  std::string session;
  fs::path out_dir, sessions_dir;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--csv" && i + 1 < args.size()) out_dir = args[++i];
    else if (args[i] == "--sessions-dir" && i + 1 < args.size()) sessions_dir = args[++i];
    else if (session.empty() && !args[i].starts_with("--")) session = args[i];
    else {
      std::cerr << "vfctl export: unexpected argument '" << args[i] << "'\n";
      return 2;
    }
  }
  if (session.empty() || out_dir.empty()) {
    std::cerr << "vfctl export: usage: export SESSION --csv DIR [--sessions-dir DIR]\n";
    return 2;
  }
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
      return 1;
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
    return 0;
  } catch (const avf::logger::ExportError& e) {
    std::cerr << "vfctl export: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace avf::vfctl
