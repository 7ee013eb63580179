// JSON conversion of every message type, built on fields.hpp.
// Enums are written as integers (their order in the IDL); docs/topics.md lists them.
#pragma once

#include <fastrtps/types/TypeObject.h>
#include <fastrtps/types/TypeObjectFactory.h>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "avf/core/escape.hpp"
#include "avf/dds/fields.hpp"

namespace avf::dds {

namespace json_detail {

// Bounded IDL strings map to eprosima::fastrtps::fixed_string<N>.
template <class D>
concept IsFixedString = requires(const D& d) {
  { d.to_string() } -> std::same_as<std::string>;
  d.c_str();
  D::max_size;
};

struct ToJson;
struct FromJson;

// How many values each IDL enum has (a JSON value outside [0, count) is refused).
constexpr std::int64_t enum_count(msg::EmgSourceKind) { return msg::EMG_SOURCE_SYNTHETIC + 1; }
constexpr std::int64_t enum_count(msg::CalibrationPrompt) { return msg::PROMPT_MVC + 1; }
constexpr std::int64_t enum_count(msg::ClutchMode) { return msg::CLUTCH_DISABLED + 1; }
constexpr std::int64_t enum_count(msg::CorridorShape) { return msg::CORRIDOR_STADIUM + 1; }
constexpr std::int64_t enum_count(msg::RobotMode) { return msg::ROBOT_MODE_FAULT + 1; }
constexpr std::int64_t enum_count(msg::TrialCondition) { return msg::CONDITION_VF + 1; }
constexpr std::int64_t enum_count(msg::CommandKind) { return msg::COMMAND_SIM_DROP_INPUT + 1; }
constexpr std::int64_t enum_count(msg::ProcessState) { return msg::PROCESS_FAULT + 1; }
constexpr std::int64_t enum_count(msg::DiagnosticLevel) { return msg::DIAG_ERROR + 1; }

// The IDL's description of the value being converted, from the TypeObjects the IDL
// compiler generates (-typeobject): a sequence's bound is there and only there (the C++
// type is a std::vector), so the bound checked comes from the IDL itself. nullptr where
// no description is known: then only what the C++ type knows is checked.
using IdlType = const eprosima::fastrtps::types::TypeIdentifier*;

// The members of the struct `id` names, or nullptr.
inline const eprosima::fastrtps::types::CompleteStructType* idl_struct(IdlType id) {
  namespace xt = eprosima::fastrtps::types;
  if (id == nullptr || id->_d() != xt::EK_COMPLETE) return nullptr;
  const xt::TypeObject* o = xt::TypeObjectFactory::get_instance()->get_type_object(id);
  if (o == nullptr || o->_d() != xt::EK_COMPLETE || o->complete()._d() != xt::TK_STRUCTURE) return nullptr;
  return &o->complete().struct_type();
}

inline IdlType idl_member(const eprosima::fastrtps::types::CompleteStructType* s, std::string_view name) {
  if (s == nullptr) return nullptr;
  for (const auto& m : s->member_seq()) {
    if (m.detail().name() == name) return &m.common().member_type_id();
  }
  return nullptr;
}

// A sequence's bound (0: unbounded) and its elements' description.
struct IdlSequence {
  std::uint32_t bound = 0;
  IdlType element = nullptr;
};
inline bool idl_sequence(IdlType id, IdlSequence& out) {
  namespace xt = eprosima::fastrtps::types;
  if (id == nullptr) return false;
  if (id->_d() == xt::TI_PLAIN_SEQUENCE_SMALL) {
    out = {id->seq_sdefn().bound(), id->seq_sdefn().element_identifier()};
    return true;
  }
  if (id->_d() == xt::TI_PLAIN_SEQUENCE_LARGE) {
    out = {id->seq_ldefn().bound(), id->seq_ldefn().element_identifier()};
    return true;
  }
  return false;
}

inline IdlType idl_array_element(IdlType id) {
  namespace xt = eprosima::fastrtps::types;
  if (id == nullptr) return nullptr;
  if (id->_d() == xt::TI_PLAIN_ARRAY_SMALL) return id->array_sdefn().element_identifier();
  if (id->_d() == xt::TI_PLAIN_ARRAY_LARGE) return id->array_ldefn().element_identifier();
  return nullptr;
}

// A DDS string ends at its first NUL: the reader would get only the text before it.
inline void refuse_nul(const std::string& text) {
  if (const auto at = text.find('\0'); at != std::string::npos) {
    throw std::invalid_argument("the string holds a NUL character (\\u0000) at offset " + std::to_string(at) +
                                ": a DDS string ends at its first NUL, the reader would get only the " +
                                std::to_string(at) + " characters before it");
  }
}

template <class F>
nlohmann::json value_to_json(F& f);

struct ToJson {
  nlohmann::json& out;
  template <class F>
  void operator()(const char* key, F& f) { out[key] = value_to_json(f); }
};

template <class F>
nlohmann::json value_to_json(F& f) {
  using D = std::remove_cvref_t<F>;
  if constexpr (std::is_enum_v<D>) {
    return static_cast<std::int64_t>(f);
  } else if constexpr (std::is_same_v<D, std::int8_t>) {
    return static_cast<int>(f);
  } else if constexpr (std::is_arithmetic_v<D> || std::is_same_v<D, std::string>) {
    return f;
  } else if constexpr (IsFixedString<D>) {
    return f.to_string();
  } else if constexpr (HasFields<D, ToJson>) {
    nlohmann::json o = nlohmann::json::object();
    ToJson v{o};
    visit_fields(f, v);
    return o;
  } else {  // std::array or std::vector
    nlohmann::json a = nlohmann::json::array();
    for (auto& e : f) a.push_back(value_to_json(e));
    return a;
  }
}

template <class F>
void value_from_json(const nlohmann::json& j, F& f, const std::string& path, IdlType idl);

struct FromJson {
  const nlohmann::json& in;
  std::string path;
  const eprosima::fastrtps::types::CompleteStructType* idl = nullptr;
  std::set<std::string> seen = {};  // the keys the type has: any other key is refused
  template <class F>
  void operator()(const char* key, F& f) {
    seen.insert(key);
    if (auto it = in.find(key); it != in.end()) value_from_json(*it, f, path + key, idl_member(idl, key));
  }
};

// An integer of type D from a JSON number that is an integer within D's range (no
// wrap: -1 is not 4294967295, 1.5 is not 1).
template <class D>
D integer_from_json(const nlohmann::json& j) {
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v > static_cast<std::uint64_t>(std::numeric_limits<D>::max())) {
      throw std::invalid_argument("value " + std::to_string(v) + " is above the largest " +
                                  std::to_string(std::numeric_limits<D>::max()));
    }
    return static_cast<D>(v);
  }
  if (j.is_number_integer()) {
    const auto v = j.get<std::int64_t>();
    if constexpr (std::is_unsigned_v<D>) {
      if (v < 0) throw std::invalid_argument("value " + std::to_string(v) + " is negative for an unsigned field");
    } else {
      if (v < static_cast<std::int64_t>(std::numeric_limits<D>::min()) ||
          v > static_cast<std::int64_t>(std::numeric_limits<D>::max())) {
        throw std::invalid_argument("value " + std::to_string(v) + " is out of the field's range");
      }
    }
    return static_cast<D>(v);
  }
  throw std::invalid_argument(std::string("expected an integer, got ") + j.type_name() +
                              (j.is_number_float() ? " " + j.dump() : std::string()));
}

template <class F>
void value_from_json(const nlohmann::json& j, F& f, const std::string& path, IdlType idl) {
  using D = std::remove_cvref_t<F>;
  try {
    if constexpr (std::is_enum_v<D>) {
      const auto v = integer_from_json<std::int64_t>(j);
      if (v < 0 || v >= enum_count(D{})) {
        throw std::invalid_argument("value " + std::to_string(v) + " is not one of the " +
                                    std::to_string(enum_count(D{})) + " values (0.." +
                                    std::to_string(enum_count(D{}) - 1) + ")");
      }
      f = static_cast<D>(v);
    } else if constexpr (std::is_same_v<D, bool>) {
      if (!j.is_boolean()) throw std::invalid_argument(std::string("expected true or false, got ") + j.type_name());
      f = j.get<bool>();
    } else if constexpr (std::is_integral_v<D>) {
      f = integer_from_json<D>(j);
    } else if constexpr (std::is_floating_point_v<D>) {
      if (!j.is_number()) throw std::invalid_argument(std::string("expected a number, got ") + j.type_name());
      const double v = j.get<double>();
      if (!std::isfinite(v)) throw std::invalid_argument("must be finite");
      f = static_cast<D>(v);
    } else if constexpr (std::is_same_v<D, std::string>) {
      auto text = j.get<D>();
      refuse_nul(text);
      f = std::move(text);
    } else if constexpr (IsFixedString<D>) {
      const auto text = j.get<std::string>();
      refuse_nul(text);  // fixed_string's assignment would cut it there, silently
      if (text.size() > D::max_size) {
        throw std::invalid_argument("string longer than " + std::to_string(D::max_size));
      }
      f = text;
    } else if constexpr (HasFields<D, FromJson>) {
      if (!j.is_object()) throw std::invalid_argument("expected an object");
      FromJson v{j, path.empty() ? path : path + ".", idl_struct(idl)};
      visit_fields(f, v);
      for (const auto& [key, value] : j.items()) {
        if (!v.seen.count(key)) {
          // The key is the input's: escaped (found by fuzz_topic_json, strict messages).
          throw std::invalid_argument("unknown field '" + v.path + escaped(key, 64) +
                                      "' (the type's fields: vfctl echo shows them)");
        }
      }
    } else if constexpr (requires { f.resize(0); }) {
      if (!j.is_array()) throw std::invalid_argument("expected an array");
      IdlSequence seq;
      if (idl_sequence(idl, seq) && seq.bound != 0 && j.size() > seq.bound) {
        // The writer would refuse the sample ("write failed"): named here instead.
        throw std::invalid_argument(std::to_string(j.size()) + " elements, more than the " +
                                    std::to_string(seq.bound) + " the IDL allows (sequence<..., " +
                                    std::to_string(seq.bound) + ">)");
      }
      if (j.size() > f.max_size()) throw std::invalid_argument("more than " + std::to_string(f.max_size()) + " elements");
      f.resize(j.size());
      for (std::size_t i = 0; i < j.size(); ++i)
        value_from_json(j[i], f[i], path + "[" + std::to_string(i) + "]", seq.element);
    } else {
      if (!j.is_array() || j.size() != f.size()) {
        throw std::invalid_argument("expected an array of " + std::to_string(f.size()));
      }
      for (std::size_t i = 0; i < f.size(); ++i)
        value_from_json(j[i], f[i], path + "[" + std::to_string(i) + "]", idl_array_element(idl));
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(path + ": " + e.what());
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    if (what.rfind(path, 0) == 0) throw;
    throw std::invalid_argument(path + ": " + what);
  }
}

}  // namespace json_detail

template <class T>
nlohmann::json to_json(const T& message) {
  return json_detail::value_to_json(const_cast<T&>(message));
}

// Fills `message` from JSON; absent fields keep their value. Throws
// std::invalid_argument naming the field on a type mismatch, an unknown field, an integer
// out of its field's range (no wrap), an enum value outside the IDL's, a non-finite
// number, a string holding a NUL, or a string or sequence longer than its IDL bound.
// The sequence bounds come from the type's TypeObject, known for every topic type
// (registered once a sample of its IDL file exists, as `message` does).
template <class T>
void from_json(const nlohmann::json& j, T& message) {
  json_detail::IdlType idl = nullptr;
  if constexpr (requires { TopicOf<T>::info; }) {
    idl = eprosima::fastrtps::types::TypeObjectFactory::get_instance()->get_type_identifier(
        std::string(TopicOf<T>::info.type), true);
  }
  json_detail::value_from_json(j, message, "", idl);
}

}  // namespace avf::dds
