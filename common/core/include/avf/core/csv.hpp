// Numeric CSV files with a header line, for the offline tools (demonstrations,
// trajectories, EMG recordings) and their outputs. Reading validates the header against
// the columns a caller needs, every row's size and every value, and throws CsvError
// naming the file, the line of the file (comments and blank lines counted, as an editor
// shows them) and the column. A value is a decimal number (parse_decimal): no hex, no
// inf or nan. Input quoted in a message is escaped (avf/core/escape.hpp).
#pragma once

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace avf::csv {

class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<std::size_t> lines;  // lines[i]: the file's line (from 1) of rows[i]
  // Index of a column; throws CsvError if absent.
  std::size_t column(const std::string& name) const;
};

// What read() accepts at most: a larger file or more data rows are refused with the
// bound in the message before they are held in memory. A row of the table costs about
// 100 bytes + 8 per column, so the defaults hold at most ~250 MB.
struct ReadLimits {
  std::size_t max_bytes = std::size_t{256} << 20;  // 256 MiB
  std::size_t max_rows = 2'000'000;                // data rows (33 min at 1 kHz)
};

// Reads `file`; `required` columns must all be present (others are kept). Lines starting
// with '#' and empty lines are skipped.
Table read(const std::filesystem::path& file, const std::vector<std::string>& required,
           const ReadLimits& limits = {});

// A decimal number, optionally surrounded by blanks (space, tab, CR):
//   [+-] (digits [. [digits]] | . digits) [(e|E) [+-] digits]
// Locale-independent. False for anything else (hex, inf, nan, a second number) and for
// a number that does not fit a finite double; `value` is then unspecified.
bool parse_decimal(std::string_view text, double& value);

// Writes a header and rows with full double precision; throws CsvError on I/O failure.
void write(const std::filesystem::path& file, const std::vector<std::string>& columns,
           const std::vector<std::vector<double>>& rows);

}  // namespace avf::csv
