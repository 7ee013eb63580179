#include "avf/logger/sqlite.hpp"

#include <sqlite3.h>

#include <cctype>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

namespace avf::logger {

const char* sql_type(ColumnType t) {
  switch (t) {
    case ColumnType::kInteger: return "INTEGER";
    case ColumnType::kReal: return "REAL";
    case ColumnType::kText: return "TEXT";
  }
  return "BLOB";
}

namespace {
bool is_identifier(std::string_view s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s) {
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}
}  // namespace

void validate(const TableSchema& schema) {
  if (!is_identifier(schema.name)) throw std::invalid_argument("table name '" + schema.name + "' is not a plain identifier");
  std::set<std::string> seen{"id", "recv_ns", "trial", "writer"};
  for (const auto& c : schema.columns) {
    if (!is_identifier(c.name)) throw std::invalid_argument(schema.name + ": column '" + c.name + "' is not a plain identifier");
    if (!seen.insert(c.name).second) throw std::invalid_argument(schema.name + ": column '" + c.name + "' repeats or is reserved");
  }
  if (schema.seq_column >= static_cast<int>(schema.columns.size()) ||
      (schema.seq_column >= 0 && schema.columns[static_cast<std::size_t>(schema.seq_column)].type != ColumnType::kInteger)) {
    throw std::invalid_argument(schema.name + ": seq_column " + std::to_string(schema.seq_column) + " is not an INTEGER column");
  }
}

std::string quote_identifier(std::string_view name) {
  std::string out = "\"";
  for (char c : name) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

Connection::Connection(const std::filesystem::path& file, Mode mode) : file_(file) {
  int flags = SQLITE_OPEN_NOMUTEX;
  switch (mode) {
    case Mode::kCreate: flags |= SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE; break;
    case Mode::kReadWrite: flags |= SQLITE_OPEN_READWRITE; break;
    case Mode::kReadOnly: flags |= SQLITE_OPEN_READONLY; break;
  }
  const int rc = sqlite3_open_v2(file.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw SqliteError("cannot open " + file.string() + ": " + msg, rc);
  }
  sqlite3_busy_timeout(db_, 5000);
}

Connection::~Connection() {
  if (db_) sqlite3_close_v2(db_);
}

void Connection::exec(std::string_view sql) {
  char* err = nullptr;
  const std::string s(sql);
  const int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = err ? err : sqlite3_errstr(rc);
    sqlite3_free(err);
    throw SqliteError(file_.string() + ": " + msg + " (in: " + s.substr(0, 200) + ")", rc);
  }
}

std::string Connection::scalar_text(std::string_view sql) {
  Statement st(*this, sql);
  return st.step() ? st.text(0) : std::string();
}

std::int64_t Connection::scalar_int(std::string_view sql) {
  Statement st(*this, sql);
  return st.step() ? st.integer(0) : 0;
}

std::int64_t Connection::last_insert_rowid() const { return sqlite3_last_insert_rowid(db_); }

Statement::Statement(Connection& c, std::string_view sql) : db_(c.raw()), sql_(sql) {
  const int rc = sqlite3_prepare_v2(db_, sql_.c_str(), static_cast<int>(sql_.size()), &stmt_, nullptr);
  if (rc != SQLITE_OK) {
    throw SqliteError(c.file().string() + ": " + sqlite3_errmsg(db_) + " (in: " + sql_.substr(0, 200) + ")", rc);
  }
}

Statement::Statement(Statement&& o) noexcept : db_(o.db_), stmt_(o.stmt_), sql_(std::move(o.sql_)) { o.stmt_ = nullptr; }

Statement::~Statement() {
  if (stmt_) sqlite3_finalize(stmt_);
}

void Statement::bind(int i, const Value& v) {
  std::visit([&](const auto& x) {
    using X = std::decay_t<decltype(x)>;
    if constexpr (std::is_same_v<X, std::monostate>) bind_null(i);
    else if constexpr (std::is_same_v<X, std::string>) bind(i, std::string_view(x));
    else bind(i, x);
  }, v);
}
void Statement::bind(int i, std::int64_t v) { sqlite3_bind_int64(stmt_, i, v); }
void Statement::bind(int i, double v) {
  // SQLite stores NaN as NULL; keep that explicit.
  if (std::isnan(v)) sqlite3_bind_null(stmt_, i);
  else sqlite3_bind_double(stmt_, i, v);
}
void Statement::bind(int i, std::string_view v) {
  sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
}
void Statement::bind_null(int i) { sqlite3_bind_null(stmt_, i); }

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw SqliteError(std::string(sqlite3_errmsg(db_)) + " (in: " + sql_.substr(0, 200) + ")", rc);
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

int Statement::columns() const { return sqlite3_column_count(stmt_); }
std::string Statement::column_name(int i) const { return sqlite3_column_name(stmt_, i); }
bool Statement::is_null(int i) const { return sqlite3_column_type(stmt_, i) == SQLITE_NULL; }
std::int64_t Statement::integer(int i) const { return sqlite3_column_int64(stmt_, i); }
double Statement::real(int i) const {
  return is_null(i) ? std::numeric_limits<double>::quiet_NaN() : sqlite3_column_double(stmt_, i);
}
std::string Statement::text(int i) const {
  const auto* p = sqlite3_column_text(stmt_, i);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i))) : std::string();
}
Value Statement::value(int i) const {
  switch (sqlite3_column_type(stmt_, i)) {
    case SQLITE_NULL: return std::monostate{};
    case SQLITE_INTEGER: return integer(i);
    case SQLITE_FLOAT: return real(i);
    default: return text(i);
  }
}

}  // namespace avf::logger
