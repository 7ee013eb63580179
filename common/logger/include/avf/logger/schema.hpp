// The logger's view of a topic: a table with typed columns, and the rows that fill it.
// The service builds one TableSchema per topic from the message's field list
// (avf/dds/fields.hpp) and flattens every sample into a Row with values in the same
// order; this library never sees a DDS type.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace avf::logger {

// One cell: NULL, INTEGER, REAL or TEXT (sequences travel as JSON text).
using Value = std::variant<std::monostate, std::int64_t, double, std::string>;

enum class ColumnType { kInteger, kReal, kText };

const char* sql_type(ColumnType t);

struct Column {
  std::string name;  // SQL identifier: [a-z0-9_]+, e.g. "tip_position_0"
  ColumnType type = ColumnType::kReal;
};

struct TableSchema {
  std::string name;            // table name, e.g. "robot_state"
  std::string topic;           // DDS topic it records, e.g. "avf/robot_state"
  std::vector<Column> columns; // the message's fields, flattened
  int seq_column = -1;         // index in columns of the per-publisher sample counter, -1: none
  // A latched topic (the current value matters, e.g. the path): its newest sample per
  // writer is also written into every session opened later, so each database holds the
  // state it started with.
  bool latched = false;
};

// What a Row carries: a sample, or (no values) a change of the topic's writers seen by
// the logger's reader: `writer` matched, or lost (unmatched: the publisher stopped or its
// participant's lease ran out).
enum class RowKind : std::uint8_t { kSample, kWriterMatched, kWriterLost };

// One received sample. `table` indexes the schema list the logger was built with;
// `writer` identifies the publishing DDS writer (hash of its GUID), so that streams of
// several publishers on one topic (pedal, heartbeats) are counted separately.
struct Row {
  std::uint32_t table = 0;
  std::int64_t recv_ns = 0;    // logger wall clock at reception [ns]
  std::uint64_t writer = 0;
  std::uint32_t trial = 0;     // filled by SessionLogger::push: trial open at reception, 0: none
  std::vector<Value> values;   // one per schema column, in order
  RowKind kind = RowKind::kSample;  // last, so that Row{table, recv_ns, ...} stays a sample
};

// Throws std::invalid_argument if a name is not a plain SQL identifier, a column repeats,
// or seq_column is out of range or not an INTEGER column.
void validate(const TableSchema& schema);

}  // namespace avf::logger
