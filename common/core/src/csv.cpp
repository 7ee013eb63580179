#include "avf/core/csv.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace avf::csv {

std::size_t Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  throw CsvError("no column '" + name + "'");
}

namespace {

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

}  // namespace

Table read(const std::filesystem::path& file, const std::vector<std::string>& required) {
  std::ifstream in(file);
  if (!in) throw CsvError(file.string() + ": cannot open file");
  Table t;
  std::string line;
  std::size_t line_no = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++line_no;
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
          throw CsvError(file.string() + ": line " + std::to_string(line_no) +
                         ": missing column '" + r + "' (header: " + have + ")");
        }
      }
      header = true;
      continue;
    }
    if (cells.size() != t.columns.size()) {
      throw CsvError(file.string() + ": line " + std::to_string(line_no) + ": " +
                     std::to_string(cells.size()) + " values, the header has " +
                     std::to_string(t.columns.size()));
    }
    std::vector<double> row(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      char* end = nullptr;
      const double v = std::strtod(cells[i].c_str(), &end);
      if (cells[i].empty() || end == cells[i].c_str() || *end != '\0') {
        throw CsvError(file.string() + ": line " + std::to_string(line_no) + ", column '" +
                       t.columns[i] + "': '" + cells[i] + "' is not a number");
      }
      if (!std::isfinite(v)) {
        throw CsvError(file.string() + ": line " + std::to_string(line_no) + ", column '" +
                       t.columns[i] + "': value is not finite");
      }
      row[i] = v;
    }
    t.rows.push_back(std::move(row));
  }
  if (!header) throw CsvError(file.string() + ": empty file (no header line)");
  return t;
}

void write(const std::filesystem::path& file, const std::vector<std::string>& columns,
           const std::vector<std::vector<double>>& rows) {
  const auto tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw CsvError(file.string() + ": cannot write");
    out.precision(17);
    for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
    out << "\n";
    for (const auto& r : rows) {
      for (std::size_t i = 0; i < r.size(); ++i) out << (i ? "," : "") << r[i];
      out << "\n";
    }
    if (!out) throw CsvError(file.string() + ": write failed");
  }
  std::filesystem::rename(tmp, file);
}

}  // namespace avf::csv
