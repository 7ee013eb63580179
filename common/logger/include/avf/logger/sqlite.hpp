// A minimal RAII wrapper of the SQLite C API: a connection and prepared statements.
// Every failure throws SqliteError with SQLite's message and the statement.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "avf/logger/schema.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace avf::logger {

class SqliteError : public std::runtime_error {
 public:
  SqliteError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

class Connection {
 public:
  enum class Mode { kCreate, kReadWrite, kReadOnly };
  // kCreate creates a missing file; the others throw SqliteError for a missing file.
  Connection(const std::filesystem::path& file, Mode mode);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void exec(std::string_view sql);
  // First column of the first row as text ("" if no row).
  std::string scalar_text(std::string_view sql);
  std::int64_t scalar_int(std::string_view sql);
  std::int64_t last_insert_rowid() const;
  sqlite3* raw() { return db_; }
  const std::filesystem::path& file() const { return file_; }

 private:
  sqlite3* db_ = nullptr;
  std::filesystem::path file_;
};

class Statement {
 public:
  Statement(Connection& c, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&& o) noexcept;

  // Parameters are 1-based as in SQLite.
  void bind(int i, const Value& v);
  void bind(int i, std::int64_t v);
  void bind(int i, double v);
  void bind(int i, std::string_view v);
  void bind_null(int i);
  // Returns true while a row is available; false when done. Throws on error.
  bool step();
  void reset();  // reset and clear bindings

  int columns() const;
  std::string column_name(int i) const;
  bool is_null(int i) const;
  std::int64_t integer(int i) const;
  double real(int i) const;
  std::string text(int i) const;
  Value value(int i) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

// Quotes an identifier for SQL ("name").
std::string quote_identifier(std::string_view name);

}  // namespace avf::logger
