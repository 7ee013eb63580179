// Shared helpers of the logger's unit tests: analytic reference paths, a scratch directory,
// a robot_state-like table and its rows.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "avf/logger/session_logger.hpp"
#include "avf/logger/sqlite.hpp"
#include "avf/path/path.hpp"

namespace avf::logger::test {

// Straight path along +x from 0 to `length`, e_t = x, e_n = z (so e_b = e_t x e_n = -y).
inline path::Path straight_path(double length = 0.2, double step = 1e-3) {
  std::vector<path::Path::Sample> s;
  const int n = static_cast<int>(std::lround(length / step));
  for (int i = 0; i <= n; ++i) {
    const double si = i * step;
    s.push_back({si, Eigen::Vector3d(si, 0, 0), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()});
  }
  return path::Path::from_samples(std::move(s), false);
}

// Closed circle of radius r about the origin in the xy plane, counter-clockwise, e_n = z.
inline path::Path circle_path(double r = 0.05, int n = 4000) {
  std::vector<path::Path::Sample> s;
  const double length = 2 * M_PI * r;
  for (int i = 0; i <= n; ++i) {
    const double a = 2 * M_PI * i / n;
    const double si = length * i / n;
    Eigen::Vector3d p(r * std::cos(a), r * std::sin(a), 0);
    Eigen::Vector3d t(-std::sin(a), std::cos(a), 0);
    if (i == n) { p = s.front().position; t = s.front().e_t; }
    s.push_back({si, p, t, Eigen::Vector3d::UnitZ()});
  }
  return path::Path::from_samples(std::move(s), true);
}

class ScratchDir {
 public:
  ScratchDir() {
    std::random_device rd;
    dir_ = std::filesystem::temp_directory_path() / ("avf-logger-test-" + std::to_string(rd()));
    std::filesystem::create_directories(dir_);
  }
  ~ScratchDir() { std::filesystem::remove_all(dir_); }
  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

// A robot_state table as the service builds it (the columns the metrics read), plus a
// topic without sequence numbers.
inline std::vector<TableSchema> test_tables() {
  TableSchema rs{"robot_state", "avf/robot_state", {}, 1};
  rs.columns = {{"stamp_ns", ColumnType::kInteger}, {"seq", ColumnType::kInteger},
                {"tip_position_0", ColumnType::kReal}, {"tip_position_1", ColumnType::kReal},
                {"tip_position_2", ColumnType::kReal}, {"f_h_0", ColumnType::kReal},
                {"f_h_1", ColumnType::kReal}, {"f_h_2", ColumnType::kReal},
                {"in_contact", ColumnType::kInteger}, {"contact_force", ColumnType::kReal},
                {"note", ColumnType::kText}};
  TableSchema hb{"heartbeat", "avf/heartbeat", {{"name", ColumnType::kText}, {"uptime_ms", ColumnType::kInteger}}, -1};
  return {rs, hb};
}

// Tip at x = 0.01 + seq * 1e-4 on the straight path, 2 mm off in y, in contact (1.5 N);
// f_h known.
inline Row robot_row(std::int64_t seq) {
  Row r;
  r.table = 0;
  r.recv_ns = seq;
  r.writer = 42;
  r.values = {seq * 1'000'000, seq, 0.01 + static_cast<double>(seq % 1500) * 1e-4, 2e-3, 0.0,
              0.0, 0.3, -0.4, std::int64_t{1}, 1.5, std::string("a,b \"q\"")};
  return r;
}

inline LoggerOptions options(const ScratchDir& d) {
  LoggerOptions o;
  o.database_dir = d.path() / "sessions";
  o.batch_rows = 500;
  o.batch_period_s = 0.02;
  return o;
}

inline std::int64_t count(const std::filesystem::path& db, const std::string& sql) {
  Connection c(db, Connection::Mode::kReadOnly);
  return c.scalar_int(sql);
}

inline ReferenceProvider straight() {
  return [](int, std::string&) {
    MetricsReference r;
    r.path = test::straight_path();
    r.source = "test";
    return std::optional<MetricsReference>(r);
  };
}

}  // namespace avf::logger::test
