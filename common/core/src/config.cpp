#include "avf/core/config.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "avf/core/escape.hpp"
#include "avf/core/format.hpp"

namespace avf::config {

namespace {

std::string join_issues(const std::string& source, const std::vector<Issue>& issues) {
  std::ostringstream os;
  os << source << ": " << issues.size() << " configuration problem"
     << (issues.size() == 1 ? "" : "s");
  for (const auto& i : issues) os << "\n  " << (i.key.empty() ? "(file)" : i.key) << ": " << i.reason;
  return os.str();
}

std::string type_name(const nlohmann::json& j) {
  return std::string(j.type_name());
}

bool in_bounds(double v, const Bounds& b) {
  if (b.min_exclusive ? !(v > b.min) : !(v >= b.min)) return false;
  return v <= b.max;
}

}  // namespace

ConfigError::ConfigError(std::string source, std::vector<Issue> issues)
    : std::runtime_error(join_issues(source, issues)),
      source_(std::move(source)),
      issues_(std::move(issues)) {}

std::string describe_bounds(const Bounds& b) {
  const bool lo = !std::isinf(b.min);
  const bool hi = !std::isinf(b.max);
  if (!lo && !hi) return "any";
  std::string s;
  s += lo ? (b.min_exclusive ? "(" : "[") + format_number(b.min) : "(-inf";
  s += ", ";
  s += hi ? format_number(b.max) + "]" : "inf)";
  return s;
}

Section::Section(const nlohmann::json* node, std::string path, BindState& state)
    : node_(node), path_(std::move(path)), state_(state) {
  if (node_ != nullptr && !node_->is_object()) {
    state_.issues.push_back({path_, "expected an object, got " + type_name(*node_)});
    node_ = nullptr;
  }
}

std::string Section::full(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

const nlohmann::json* Section::find(std::string_view key) {
  declared_.emplace_back(key);
  if (node_ == nullptr) return nullptr;
  auto it = node_->find(std::string(key));
  if (it == node_->end() || it->is_null()) return nullptr;
  return &*it;
}

void Section::document(std::string_view key, std::string type, std::string def,
                       std::string unit, std::string range, std::string_view description) {
  state_.docs.push_back({full(key), std::move(type), std::move(def), std::move(unit),
                         std::move(range), std::string(description)});
}

void Section::number(std::string_view key, double& value, Bounds bounds,
                     std::string_view unit, std::string_view description) {
  document(key, "number", format_number(value), std::string(unit), describe_bounds(bounds),
           description);
  const auto* j = find(key);
  if (j == nullptr) return;
  if (!j->is_number()) {
    state_.issues.push_back({full(key), "expected a number, got " + type_name(*j) + " " + j->dump()});
    return;
  }
  const double v = j->get<double>();
  if (!std::isfinite(v)) {
    state_.issues.push_back({full(key), "must be finite"});
    return;
  }
  if (!in_bounds(v, bounds)) {
    state_.issues.push_back({full(key), "value " + format_number(v) + " is out of range " +
                                            describe_bounds(bounds)});
    return;
  }
  value = v;
}

void Section::integer(std::string_view key, std::int64_t& value, Bounds bounds,
                      std::string_view unit, std::string_view description) {
  document(key, "integer", std::to_string(value), std::string(unit), describe_bounds(bounds),
           description);
  const auto* j = find(key);
  if (j == nullptr) return;
  if (!j->is_number_integer()) {
    state_.issues.push_back({full(key), "expected an integer, got " + type_name(*j) + " " + j->dump()});
    return;
  }
  const auto v = j->get<std::int64_t>();
  if (!in_bounds(static_cast<double>(v), bounds)) {
    state_.issues.push_back({full(key), "value " + std::to_string(v) + " is out of range " +
                                            describe_bounds(bounds)});
    return;
  }
  value = v;
}

void Section::boolean(std::string_view key, bool& value, std::string_view description) {
  document(key, "boolean", value ? "true" : "false", "", "", description);
  const auto* j = find(key);
  if (j == nullptr) return;
  if (!j->is_boolean()) {
    state_.issues.push_back({full(key), "expected true or false, got " + type_name(*j) + " " + j->dump()});
    return;
  }
  value = j->get<bool>();
}

void Section::string(std::string_view key, std::string& value, std::string_view description,
                     std::vector<std::string> choices) {
  std::string range;
  for (const auto& c : choices) range += (range.empty() ? "" : ", ") + c;
  document(key, "string", "\"" + value + "\"", "", range, description);
  const auto* j = find(key);
  if (j == nullptr) return;
  if (!j->is_string()) {
    state_.issues.push_back({full(key), "expected a string, got " + type_name(*j) + " " + j->dump()});
    return;
  }
  auto v = j->get<std::string>();
  if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end()) {
    state_.issues.push_back({full(key), "\"" + v + "\" is not one of " + range});
    return;
  }
  value = std::move(v);
}

void Section::path(std::string_view key, std::filesystem::path& value,
                   std::string_view description) {
  document(key, "path", "\"" + value.string() + "\"", "", "", description);
  const auto* j = find(key);
  if (j == nullptr) return;
  if (!j->is_string()) {
    state_.issues.push_back({full(key), "expected a path string, got " + type_name(*j)});
    return;
  }
  std::filesystem::path p = j->get<std::string>();
  if (!p.empty() && p.is_relative() && !state_.base_dir.empty()) p = state_.base_dir / p;
  value = p.lexically_normal();
}

void Section::numbers(std::string_view key, double* values, std::size_t count, Bounds bounds,
                      std::string_view unit, std::string_view description) {
  std::string def = "[";
  for (std::size_t i = 0; i < count; ++i) def += (i ? ", " : "") + format_number(values[i]);
  def += "]";
  document(key, "number[" + std::to_string(count) + "]", def, std::string(unit),
           describe_bounds(bounds), description);
  const auto* j = find(key);
  if (j == nullptr) return;
  if (!j->is_array() || j->size() != count) {
    state_.issues.push_back({full(key), "expected an array of " + std::to_string(count) +
                                            " numbers, got " + j->dump()});
    return;
  }
  for (std::size_t i = 0; i < count; ++i) {
    const auto& e = (*j)[i];
    const std::string k = full(key) + "[" + std::to_string(i) + "]";
    if (!e.is_number() || !std::isfinite(e.get<double>())) {
      state_.issues.push_back({k, "expected a finite number, got " + e.dump()});
      return;
    }
    if (!in_bounds(e.get<double>(), bounds)) {
      state_.issues.push_back({k, "value " + e.dump() + " is out of range " + describe_bounds(bounds)});
      return;
    }
  }
  for (std::size_t i = 0; i < count; ++i) values[i] = (*j)[i].get<double>();
}

void Section::section(std::string_view key, std::string_view description,
                      const std::function<void(Section&)>& declare) {
  (void)description;
  const auto* j = find(key);
  Section child(j, full(key), state_);
  declare(child);
  child.finish();
}

void Section::require(bool ok, std::string_view key, std::string reason) {
  if (!ok) state_.issues.push_back({full(key), std::move(reason)});
}

void Section::finish() {
  if (node_ == nullptr) return;
  for (const auto& [k, v] : node_->items()) {
    if (std::find(declared_.begin(), declared_.end(), k) == declared_.end()) {
      // The key as the file has it may hold any byte: escaped.
      state_.issues.push_back(
          {full(escaped(k, 64)), "unknown key (misspelt? see docs/configuration.md)"});
    }
  }
}

nlohmann::json read_json_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file.string(), {{"", "cannot open file"}});
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  // Byte offset -> "line L, column C" for a person.
  auto where = [&text](std::size_t pos) {
    pos = std::min(pos, text.size());
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n');
    const auto last_nl = text.rfind('\n', pos == 0 ? 0 : pos - 1);
    const auto column = last_nl == std::string::npos ? pos + 1 : pos - last_nl;
    return "line " + std::to_string(line) + ", column " + std::to_string(column);
  };
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.what() carries the byte position, and quotes the last bytes read raw: escaped.
    const std::size_t pos = e.byte == 0 ? 0 : e.byte - 1;
    throw ConfigError(file.string(),
                      {{"", "malformed JSON at " + where(pos) + ": " + escaped(e.what(), 240)}});
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond a double (1e400): nlohmann quotes the number but not its place,
    // so the place is where that text first occurs.
    const std::string what = e.what();
    const auto open = what.find('\''), close = what.rfind('\'');
    const auto at = open != std::string::npos && close > open
                        ? text.find(what.substr(open + 1, close - open - 1))
                        : std::string::npos;
    const std::string place = at == std::string::npos ? std::string() : " at " + where(at);
    throw ConfigError(file.string(),
                      {{"", "number out of range" + place + ": " + escaped(what, 240)}});
  }
}

void bind_or_throw(const nlohmann::json& root, const std::filesystem::path& base_dir,
                   const std::string& source, const std::function<void(Section&)>& declare) {
  BindState state;
  state.base_dir = base_dir;
  Section top(&root, "", state);
  declare(top);
  top.finish();
  if (!state.issues.empty()) throw ConfigError(source, std::move(state.issues));
}

std::vector<ParamDoc> document(const std::function<void(Section&)>& declare) {
  BindState state;
  Section top(nullptr, "", state);
  declare(top);
  return std::move(state.docs);
}

std::string docs_to_markdown(const std::vector<ParamDoc>& docs) {
  auto escape = [](const std::string& text) {
    std::string out;
    for (char c : text) {
      if (c == '|') out += '\\';
      out += c;
    }
    return out;
  };
  std::ostringstream os;
  os << "| key | type | default | unit | range | description |\n";
  os << "|---|---|---|---|---|---|\n";
  for (const auto& d : docs) {
    os << "| `" << d.key << "` | " << d.type << " | `" << d.default_value << "` | " << d.unit
       << " | " << escape(d.range) << " | " << escape(d.description) << " |\n";
  }
  return os.str();
}

}  // namespace avf::config
