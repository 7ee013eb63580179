// JSON conversion of every message type, built on fields.hpp.
// Enums are written as integers (their order in the IDL); docs/topics.md lists them.
#pragma once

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
  template <class F>
  void operator()(const char* key, F& f) {
    if (auto it = in.find(key); it != in.end()) value_from_json(*it, f, path + key);
  }
};

template <class F>
void value_from_json(const nlohmann::json& j, F& f, const std::string& path) {
  using D = std::remove_cvref_t<F>;
  try {
    if constexpr (std::is_enum_v<D>) {
      f = static_cast<D>(j.get<std::int64_t>());
    } else if constexpr (std::is_arithmetic_v<D> || std::is_same_v<D, std::string>) {
      f = j.get<D>();
    } else if constexpr (IsFixedString<D>) {
      const auto text = j.get<std::string>();
      if (text.size() > D::max_size) {
        throw std::invalid_argument("string longer than " + std::to_string(D::max_size));
      }
      f = text;
    } else if constexpr (HasFields<D, FromJson>) {
      if (!j.is_object()) throw std::invalid_argument("expected an object");
      FromJson v{j, path + "."};
      visit_fields(f, v);
    } else if constexpr (requires { f.resize(0); }) {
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
// std::invalid_argument naming the field on a type mismatch.
template <class T>
void from_json(const nlohmann::json& j, T& message) {
  json_detail::value_from_json(j, message, "");
}

}  // namespace avf::dds
