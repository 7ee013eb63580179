#include "avf/core/csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

#include "avf/core/escape.hpp"

namespace avf::csv {

std::size_t Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  throw CsvError("no column '" + escaped(name) + "'");
}

namespace {

// A file name in a message: escaped like any input, with room for a long path.
std::string quoted_file(const std::filesystem::path& file) { return escaped(file.string(), 240); }

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

enum class Number { kOk, kNotDecimal, kNotFinite };

bool blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }
bool digit(char c) { return c >= '0' && c <= '9'; }

Number decimal(std::string_view text, double& value) {
  std::size_t b = 0, e = text.size();
  while (b < e && blank(text[b])) ++b;
  while (e > b && blank(text[e - 1])) --e;
  const std::string_view s = text.substr(b, e - b);
  // The grammar of parse_decimal, checked by hand: std::from_chars alone would take
  // "inf" and "nan", std::strtod hex and the locale's decimal point.
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < s.size() && digit(s[i])) ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && digit(s[i])) ++i, ++digits;
  }
  if (digits == 0) return Number::kNotDecimal;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exponent_digits = 0;
    while (i < s.size() && digit(s[i])) ++i, ++exponent_digits;
    if (exponent_digits == 0) return Number::kNotDecimal;
  }
  if (i != s.size()) return Number::kNotDecimal;
  // from_chars does not take a leading '+'.
  const char* first = s.data() + (s[0] == '+' ? 1 : 0);
  const char* last = s.data() + s.size();
  const auto r = std::from_chars(first, last, value, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range) {
    // Overflow is not finite; underflow is a tiny number, as strtod gives it (the text
    // is a plain decimal number by now, so the locale cannot matter).
    value = std::strtod(std::string(s).c_str(), nullptr);
  } else if (r.ec != std::errc() || r.ptr != last) {
    return Number::kNotDecimal;
  }
  return std::isfinite(value) ? Number::kOk : Number::kNotFinite;
}

}  // namespace

bool parse_decimal(std::string_view text, double& value) { return decimal(text, value) == Number::kOk; }

Table read(const std::filesystem::path& file, const std::vector<std::string>& required,
           const ReadLimits& limits) {
  const std::string name = quoted_file(file);
  std::error_code size_error;
  const auto size = std::filesystem::file_size(file, size_error);
  if (!size_error && size > limits.max_bytes) {
    // Refused before anything is read: a 50 MB file must not cost memory to be refused.
    throw CsvError(name + ": the file has " + std::to_string(size) + " bytes, more than the " +
                   std::to_string(limits.max_bytes) + " bytes this reader accepts");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw CsvError(name + ": cannot open file");
  Table t;
  std::string line;
  std::size_t line_no = 0, bytes = 0;
  bool header = false;
  auto at = [&](std::size_t n) { return name + ": line " + std::to_string(n); };
  while (std::getline(in, line)) {
    ++line_no;
    bytes += line.size() + 1;
    if (bytes > limits.max_bytes + 1) {  // not a regular file, or it grew while read
      throw CsvError(name + ": more than the " + std::to_string(limits.max_bytes) +
                     " bytes this reader accepts (at line " + std::to_string(line_no) + ")");
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    auto cells = split(line);
    if (!header) {
      t.columns = cells;
      for (const auto& r : required) {
        bool found = false;
        for (const auto& c : t.columns) found |= c == r;
        if (!found) {
          std::string have;
          for (const auto& c : t.columns) have += (have.empty() ? "" : ",") + c;
          throw CsvError(at(line_no) + ": missing column '" + r + "' (header: " + escaped(have, 120) + ")");
        }
      }
      header = true;
      continue;
    }
    if (t.rows.size() == limits.max_rows) {
      throw CsvError(at(line_no) + ": more than " + std::to_string(limits.max_rows) +
                     " data rows, the most this reader accepts");
    }
    if (cells.size() != t.columns.size()) {
      throw CsvError(at(line_no) + ": " + std::to_string(cells.size()) + " values, the header has " +
                     std::to_string(t.columns.size()));
    }
    std::vector<double> row(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const Number n = decimal(cells[i], row[i]);
      if (n == Number::kOk) continue;
      throw CsvError(at(line_no) + ", column '" + escaped(t.columns[i]) + "': '" + escaped(cells[i]) +
                     (n == Number::kNotDecimal ? "' is not a decimal number"
                                               : "' is not finite (too large for a double)"));
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(line_no);
  }
  if (!header) throw CsvError(name + ": empty file (no header line)");
  return t;
}

void write(const std::filesystem::path& file, const std::vector<std::string>& columns,
           const std::vector<std::vector<double>>& rows) {
  const auto tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw CsvError(quoted_file(file) + ": cannot write");
    out.precision(17);
    for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
    out << "\n";
    for (const auto& r : rows) {
      for (std::size_t i = 0; i < r.size(); ++i) out << (i ? "," : "") << r[i];
      out << "\n";
    }
    if (!out) throw CsvError(quoted_file(file) + ": write failed");
  }
  std::filesystem::rename(tmp, file);
}

}  // namespace avf::csv
