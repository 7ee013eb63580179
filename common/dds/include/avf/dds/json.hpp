// JSON conversion of every message type, built on fields.hpp.
// Enums are written as integers (their order in the IDL); docs/topics.md lists them.
#pragma once

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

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
constexpr std::int64_t enum_count(msg::ClutchMode) { return msg::CLUTCH_DISABLED + 1; }
constexpr std::int64_t enum_count(msg::CorridorShape) { return msg::CORRIDOR_STADIUM + 1; }
constexpr std::int64_t enum_count(msg::RobotMode) { return msg::ROBOT_MODE_FAULT + 1; }
constexpr std::int64_t enum_count(msg::TrialCondition) { return msg::CONDITION_VF + 1; }
constexpr std::int64_t enum_count(msg::CommandKind) { return msg::COMMAND_SIM_RESET_ROBOT + 1; }
constexpr std::int64_t enum_count(msg::ProcessState) { return msg::PROCESS_FAULT + 1; }
constexpr std::int64_t enum_count(msg::DiagnosticLevel) { return msg::DIAG_ERROR + 1; }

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
void value_from_json(const nlohmann::json& j, F& f, const std::string& path);

struct FromJson {
  const nlohmann::json& in;
  std::string path;
  std::set<std::string> seen = {};  // the keys the type has: any other key is refused
  template <class F>
  void operator()(const char* key, F& f) {
    seen.insert(key);
    if (auto it = in.find(key); it != in.end()) value_from_json(*it, f, path + key);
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
void value_from_json(const nlohmann::json& j, F& f, const std::string& path) {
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
      f = j.get<D>();
    } else if constexpr (IsFixedString<D>) {
      const auto text = j.get<std::string>();
      if (text.size() > D::max_size) {
        throw std::invalid_argument("string longer than " + std::to_string(D::max_size));
      }
      f = text;
    } else if constexpr (HasFields<D, FromJson>) {
      if (!j.is_object()) throw std::invalid_argument("expected an object");
      FromJson v{j, path.empty() ? path : path + "."};
      visit_fields(f, v);
      for (const auto& [key, value] : j.items()) {
        if (!v.seen.count(key)) {
          throw std::invalid_argument("unknown field '" + v.path + key.substr(0, 64) +
                                      "' (the type's fields: vfctl echo shows them)");
        }
      }
    } else if constexpr (requires { f.resize(0); }) {
      if (!j.is_array()) throw std::invalid_argument("expected an array");
      if constexpr (requires { f.max_size(); }) {
        if (j.size() > f.max_size()) throw std::invalid_argument("more than " + std::to_string(f.max_size()) + " elements");
      }
      f.resize(j.size());
      for (std::size_t i = 0; i < j.size(); ++i) value_from_json(j[i], f[i], path + "[" + std::to_string(i) + "]");
    } else {
      if (!j.is_array() || j.size() != f.size()) {
        throw std::invalid_argument("expected an array of " + std::to_string(f.size()));
      }
      for (std::size_t i = 0; i < f.size(); ++i) value_from_json(j[i], f[i], path + "[" + std::to_string(i) + "]");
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
// number or a string or sequence longer than its bound.
template <class T>
void from_json(const nlohmann::json& j, T& message) {
  json_detail::value_from_json(j, message, "");
}

}  // namespace avf::dds
