#include "avf/emg/emg_recording.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "avf/core/csv.hpp"
#include "avf/core/escape.hpp"

namespace avf::emg {

namespace {

using csv::CsvError;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

// A decimal number (csv::parse_decimal: no hex, inf or nan), as in every CSV we read.
bool parse_number(const std::string& cell, double& v) { return csv::parse_decimal(cell, v); }

std::string quoted_file(const std::filesystem::path& file) { return escaped(file.string(), 240); }

std::int8_t channel_value(double v, const std::filesystem::path& file, std::size_t line,
                          const std::string& column) {
  if (v != std::round(v) || v < -128 || v > 127) {
    char value[32];
    std::snprintf(value, sizeof value, "%.17g", v);
    throw CsvError(quoted_file(file) + ": line " + std::to_string(line) + ", column '" + column +
                   "': " + value + " is not an integer in [-128, 127]");
  }
  return static_cast<std::int8_t>(v);
}

EmgRecording read_libemg(const std::filesystem::path& file, double rate_hz) {
  std::ifstream in(file);
  EmgRecording r;
  r.format = "libemg";
  r.sample_rate_hz = rate_hz;
  std::string line;
  std::size_t line_no = 0;
  const double period_ns = 1e9 / rate_hz;
  const csv::ReadLimits limits;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (r.samples.size() == limits.max_rows) {
      throw CsvError(quoted_file(file) + ": line " + std::to_string(line_no) + ": more than " +
                     std::to_string(limits.max_rows) + " data rows, the most this reader accepts");
    }
    const auto cells = split(line);
    if (cells.size() != kChannels) {
      throw CsvError(quoted_file(file) + ": line " + std::to_string(line_no) + ": " +
                     std::to_string(cells.size()) + " values, a LibEMG Myo file has 8");
    }
    EmgSample s;
    s.sample_index = r.samples.size();
    s.device_time_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(s.sample_index) * period_ns));
    for (std::size_t c = 0; c < kChannels; ++c) {
      double v = 0;
      const std::string col = "ch" + std::to_string(c);
      if (!parse_number(cells[c], v)) {
        throw CsvError(quoted_file(file) + ": line " + std::to_string(line_no) + ", column '" + col +
                       "': '" + escaped(cells[c]) + "' is not a decimal number");
      }
      s.channel[c] = channel_value(v, file, line_no, col);
    }
    r.samples.push_back(s);
  }
  return r;
}

}  // namespace

EmgRecording read_emg_csv(const std::filesystem::path& file, double libemg_rate_hz) {
  // The bound of every CSV reader, before the first byte is read.
  const csv::ReadLimits limits;
  std::error_code size_error;
  const auto size = std::filesystem::file_size(file, size_error);
  if (!size_error && size > limits.max_bytes) {
    throw CsvError(quoted_file(file) + ": the file has " + std::to_string(size) + " bytes, more than the " +
                   std::to_string(limits.max_bytes) + " bytes this reader accepts");
  }
  std::ifstream in(file);
  if (!in) throw CsvError(quoted_file(file) + ": cannot open file");
  // Peek: the first data line decides the format; comments may carry the rate.
  std::string line;
  double comment_rate = 0;
  bool numeric_first = false;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto k = line.find("sample_rate_hz=");
      if (k != std::string::npos) {
        // The value runs to the next separator of the comment ("; " or the end).
        const std::string value = line.substr(k + 15, line.find_first_of("; \t", k + 15) - (k + 15));
        if (!parse_number(value, comment_rate) || !(comment_rate > 0)) {
          throw CsvError(quoted_file(file) + ": line " + std::to_string(line_no) + ": sample_rate_hz '" +
                         escaped(value) + "' is not a positive decimal number");
        }
      }
      continue;
    }
    numeric_first = true;
    for (const auto& cell : split(line)) {
      double v = 0;
      numeric_first &= parse_number(cell, v);
    }
    break;
  }
  in.close();
  if (numeric_first) return read_libemg(file, libemg_rate_hz);

  std::vector<std::string> required = {"t"};
  for (std::size_t c = 0; c < kChannels; ++c) required.push_back("ch" + std::to_string(c));
  const csv::Table t = csv::read(file, required);
  std::size_t col[kChannels];
  for (std::size_t c = 0; c < kChannels; ++c) col[c] = t.column(required[c + 1]);
  const std::size_t t_col = t.column("t");
  long seq_col = -1;
  for (std::size_t i = 0; i < t.columns.size(); ++i) {
    if (t.columns[i] == "seq") seq_col = static_cast<long>(i);
  }
  EmgRecording r;
  r.format = "avf";
  r.samples.reserve(t.rows.size());
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& row = t.rows[i];
    EmgSample s;
    if (!(std::abs(row[t_col]) <= 1e9)) {  // nanoseconds must fit 64 bits (llround)
      throw CsvError(quoted_file(file) + ": line " + std::to_string(t.lines[i]) + ", column 't': " +
                     std::to_string(row[t_col]) + " s is beyond +-1e9 s");
    }
    s.device_time_ns = static_cast<std::int64_t>(std::llround(row[t_col] * 1e9));
    if (seq_col >= 0) {
      const double q = row[static_cast<std::size_t>(seq_col)];
      // Bounded as t is: a double beyond 2^64 cast to uint64_t is undefined behaviour,
      // and above 2^53 a double no longer holds every integer (the increase check would
      // compare rounded indexes).
      constexpr double kMaxSeq = 9007199254740992.0;  // 2^53
      if (!(q >= 0 && q <= kMaxSeq && q == std::round(q))) {
        char value[32];
        std::snprintf(value, sizeof value, "%.17g", q);
        throw CsvError(quoted_file(file) + ": line " + std::to_string(t.lines[i]) + ", column 'seq': " + value +
                       " is not an integer in [0, " + std::to_string(static_cast<std::uint64_t>(kMaxSeq)) +
                       "] (2^53)");
      }
      s.sample_index = static_cast<std::uint64_t>(q);
    } else {
      s.sample_index = i;
    }
    for (std::size_t c = 0; c < kChannels; ++c) {
      s.channel[c] = channel_value(row[col[c]], file, t.lines[i], required[c + 1]);
    }
    if (!r.samples.empty() && (s.device_time_ns <= r.samples.back().device_time_ns ||
                               (seq_col >= 0 && s.sample_index <= r.samples.back().sample_index))) {
      throw CsvError(quoted_file(file) + ": line " + std::to_string(t.lines[i]) +
                     ": t and seq must increase");
    }
    r.samples.push_back(s);
  }
  if (comment_rate > 0) {
    r.sample_rate_hz = comment_rate;
  } else if (r.samples.size() >= 2) {
    // No stated rate: from the time span and the sample indexes (gaps included).
    const auto& a = r.samples.front();
    const auto& b = r.samples.back();
    r.sample_rate_hz = static_cast<double>(b.sample_index - a.sample_index) * 1e9 /
                       static_cast<double>(b.device_time_ns - a.device_time_ns);
  }
  return r;
}

void write_emg_csv(const std::filesystem::path& file, const EmgRecording& r) {
  const std::string tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw CsvError(quoted_file(file) + ": cannot write");
    out << "# avf-emg-recording v1; sample_rate_hz=" << r.sample_rate_hz << "\n";
    out << "t,seq";
    for (std::size_t c = 0; c < kChannels; ++c) out << ",ch" << c;
    out << "\n";
    char buf[64];
    for (const auto& s : r.samples) {
      // Nanoseconds printed exactly, so that a round trip is sample-exact.
      const std::int64_t ns = s.device_time_ns;
      const char* sign = ns < 0 ? "-" : "";
      const std::int64_t a = ns < 0 ? -ns : ns;
      std::snprintf(buf, sizeof buf, "%s%lld.%09lld", sign, static_cast<long long>(a / 1'000'000'000),
                    static_cast<long long>(a % 1'000'000'000));
      out << buf << ',' << s.sample_index;
      for (std::size_t c = 0; c < kChannels; ++c) out << ',' << static_cast<int>(s.channel[c]);
      out << '\n';
    }
    if (!out) throw CsvError(quoted_file(file) + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw CsvError(quoted_file(file) + ": cannot replace: " + ec.message());
}

}  // namespace avf::emg
