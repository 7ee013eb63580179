#include "avf/logger/csv_export.hpp"

#include <cstdio>
#include <fstream>
#include <vector>

#include "avf/logger/sqlite.hpp"

namespace avf::logger {

namespace {

void write_cell(std::ostream& os, const Value& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) {
    os << *i;
  } else if (const auto* d = std::get_if<double>(&v)) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.17g", *d);
    os << buf;
  } else if (const auto* s = std::get_if<std::string>(&v)) {
    if (s->find_first_of(",\"\n\r") == std::string::npos) {
      os << *s;
    } else {
      os << '"';
      for (char c : *s) {
        if (c == '"') os << '"';
        os << c;
      }
      os << '"';
    }
  }
}

}  // namespace

std::map<std::string, std::size_t> export_csv(const std::filesystem::path& database,
                                              const std::filesystem::path& out_dir) {
  namespace fs = std::filesystem;
  if (!fs::exists(database)) throw ExportError("no session database " + database.string());
  if (!fs::is_regular_file(database)) throw ExportError(database.string() + " is not a file");
  std::map<std::string, std::size_t> counts;
  try {
    Connection db(database, Connection::Mode::kReadOnly);
    std::vector<std::string> tables;
    {
      Statement st(db, "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name");
      while (st.step()) tables.push_back(st.text(0));
    }
    for (const char* required : {"sessions", "trials", "metrics", "gaps"}) {
      bool found = false;
      for (const auto& t : tables) found |= t == required;
      if (!found) throw ExportError(database.string() + " is not a session database (no '" + required + "' table)");
    }
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (!fs::is_directory(out_dir)) throw ExportError("cannot create " + out_dir.string() + (ec ? ": " + ec.message() : ""));
    for (const auto& t : tables) {
      const fs::path file = out_dir / (t + ".csv");
      std::ofstream out(file);
      if (!out) throw ExportError("cannot write " + file.string());
      Statement st(db, "SELECT * FROM " + quote_identifier(t) + " ORDER BY rowid");
      for (int c = 0; c < st.columns(); ++c) out << (c ? "," : "") << st.column_name(c);
      out << "\n";
      std::size_t n = 0;
      while (st.step()) {
        for (int c = 0; c < st.columns(); ++c) {
          if (c) out << ',';
          write_cell(out, st.value(c));
        }
        out << "\n";
        ++n;
      }
      out.close();
      if (!out) throw ExportError("cannot write " + file.string() + " (disk full?)");
      counts[t] = n;
    }
  } catch (const SqliteError& e) {
    throw ExportError(database.string() + " cannot be read as a session database: " + e.what());
  }
  return counts;
}

}  // namespace avf::logger
