// Conversion of every message type into the logger's tables (avf/logger/schema.hpp),
// driven by the field lists of avf/dds/fields.hpp, so a field added to the IDL becomes a
// column without code here:
//   integer, enum, boolean       -> INTEGER (uint64 as its two's-complement int64 bits)
//   float, double                -> REAL (NaN stored as NULL)
//   string                       -> TEXT
//   fixed array T[N] of numbers  -> N columns name_0 .. name_{N-1}
//   bounded sequence, struct     -> TEXT holding the JSON of the value (json.hpp's form)
// The per-publisher counter `seq`, where a type has one, is the table's seq_column.
#pragma once

#include <array>
#include <string>
#include <type_traits>
#include <vector>

#include "avf/dds/json.hpp"
#include "avf/logger/schema.hpp"

namespace avf::dds {
namespace rows_detail {

template <class D>
constexpr logger::ColumnType column_type() {
  if constexpr (std::is_floating_point_v<D>) return logger::ColumnType::kReal;
  else if constexpr (std::is_arithmetic_v<D> || std::is_enum_v<D>) return logger::ColumnType::kInteger;
  else return logger::ColumnType::kText;
}

template <class D>
logger::Value scalar_value(const D& f) {
  if constexpr (std::is_floating_point_v<D>) return static_cast<double>(f);
  else if constexpr (std::is_same_v<D, bool>) return static_cast<std::int64_t>(f ? 1 : 0);
  else if constexpr (std::is_enum_v<D> || std::is_arithmetic_v<D>) return static_cast<std::int64_t>(f);
  else if constexpr (json_detail::IsFixedString<D>) return f.to_string();
  else if constexpr (std::is_same_v<D, std::string>) return f;
  else return json_detail::value_to_json(const_cast<D&>(f)).dump();  // sequence or struct
}

template <class D>
constexpr bool is_scalar() {
  return std::is_arithmetic_v<D> || std::is_enum_v<D> || json_detail::IsFixedString<D> ||
         std::is_same_v<D, std::string>;
}

// A fixed array of scalars (flattened into columns), as opposed to one of structs.
template <class D>
struct IsScalarArray : std::false_type {};
template <class E, std::size_t N>
struct IsScalarArray<std::array<E, N>> : std::bool_constant<is_scalar<E>()> {};

struct SchemaBuilder {
  logger::TableSchema& schema;
  template <class F>
  void operator()(const char* key, F& f) {
    using D = std::remove_cvref_t<F>;
    if constexpr (IsScalarArray<D>::value) {
      for (std::size_t i = 0; i < f.size(); ++i) {
        schema.columns.push_back({std::string(key) + "_" + std::to_string(i), column_type<typename D::value_type>()});
      }
    } else if constexpr (is_scalar<D>()) {
      if (std::string_view(key) == "seq") schema.seq_column = static_cast<int>(schema.columns.size());
      schema.columns.push_back({key, column_type<D>()});
    } else {
      schema.columns.push_back({key, logger::ColumnType::kText});
    }
  }
};

struct RowFiller {
  std::vector<logger::Value>& out;
  template <class F>
  void operator()(const char*, F& f) {
    using D = std::remove_cvref_t<F>;
    if constexpr (IsScalarArray<D>::value) {
      for (const auto& e : f) out.push_back(scalar_value(e));
    } else {
      out.push_back(scalar_value(f));
    }
  }
};

}  // namespace rows_detail

// Table name of a topic: its last path component ("avf/sim/hand_wrench" -> "hand_wrench").
inline std::string table_name(std::string_view topic) { return std::string(topic.substr(topic.rfind('/') + 1)); }

template <class T>
logger::TableSchema schema_of() {
  logger::TableSchema s;
  s.name = table_name(dds::TopicOf<T>::info.name);
  s.topic = std::string(dds::TopicOf<T>::info.name);
  s.latched = dds::TopicOf<T>::info.qos == topics::kQosLatched;
  T sample;
  rows_detail::SchemaBuilder b{s};
  visit_fields(sample, b);
  return s;
}

template <class T>
void fill_values(const T& sample, std::vector<logger::Value>& out) {
  out.clear();
  rows_detail::RowFiller f{out};
  visit_fields(const_cast<T&>(sample), f);
}

// The tables of every topic (topics::kAll), in its order: table i is topic i's.
inline std::vector<logger::TableSchema> all_schemas() {
  std::vector<logger::TableSchema> tables;
  for (const auto& t : topics::kAll) {
    dds::with_topic_type(t.name, [&]<class T>() { tables.push_back(schema_of<T>()); });
  }
  return tables;
}

}  // namespace avf::dds
