// Numeric CSV files with a header line, for the offline tools (demonstrations,
// trajectories, EMG recordings) and their outputs. Reading validates the header against
// the columns a caller needs, every row's size and every value's finiteness, and throws
// CsvError naming the file, line and column.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace avf::csv {

class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  // Index of a column; throws CsvError if absent.
  std::size_t column(const std::string& name) const;
};

// Reads `file`; `required` columns must all be present (others are kept). Lines starting
// with '#' and empty lines are skipped.
Table read(const std::filesystem::path& file, const std::vector<std::string>& required);

// Writes a header and rows with full double precision; throws CsvError on I/O failure.
void write(const std::filesystem::path& file, const std::vector<std::string>& columns,
           const std::vector<std::vector<double>>& rows);

}  // namespace avf::csv
