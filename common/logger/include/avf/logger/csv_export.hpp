// Offline export of a session database to plain CSV: one file per table (every topic
// table, sessions, trials, metrics, gaps, events), RFC 4180 quoting, a header row with the
// column names, NULL as an empty cell, REAL with 17 significant digits.
#pragma once

#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

namespace avf::logger {

class ExportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Rows written per table (file name: <table>.csv). Throws ExportError with a sentence for
// a missing file, a file that is not a session database, or an unwritable directory.
std::map<std::string, std::size_t> export_csv(const std::filesystem::path& database,
                                              const std::filesystem::path& out_dir);

}  // namespace avf::logger
