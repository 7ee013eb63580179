// The path file (JSON), format version 1:
//
//   {
//     "format": "avf-path", "version": 1,
//     "length": L [m], "closed": bool, "table_step": [m],
//     "spline": { "degree": 3, "knots": [u...], "control_positions": [[x,y,z]...],
//                 "control_axes": [[x,y,z]...], "u_of_s": [u...] }   or null,
//     "table":  { "s": [...], "position": [[x,y,z]...], "e_t": [[...]...], "e_n": [[...]...] }
//   }
//
// The table is what evaluation uses; from_json keeps it bit for bit (nlohmann writes
// doubles in their shortest round-trip form), so a path read back evaluates exactly as
// the one written. The spline is kept to re-sample the path at another step; from_json
// checks it against the table. Every error names the key: "path file: table.e_n[17]: ...".
#include <cmath>
#include <cstdio>
#include <string>

#include "avf/path/path.hpp"
#include "path_bspline.hpp"

namespace avf::path {

namespace {

using nlohmann::json;

constexpr const char* kFormat = "avf-path";
constexpr int kVersion = 1;
// A table sample and the spline at the same s may differ by the Hermite interpolation
// error of the table (1e-9 m at 0.2 mm steps on a 2 mm radius); more is another path.
constexpr double kTableOnSplineTolerance = 1e-5;

[[noreturn]] void bad(const std::string& what) { throw PathError(what); }

std::string fmt(const char* format, double a, double b = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b);
  return buf;
}

const json& member(const json& j, const char* key, const std::string& where) {
  if (!j.is_object()) bad(where + " must be an object");
  const auto it = j.find(key);
  if (it == j.end()) bad("missing key '" + (where.empty() ? std::string() : where + ".") + key + "'");
  return *it;
}

std::string join(const std::string& where, const char* key) {
  return where.empty() ? std::string(key) : where + "." + key;
}

double number(const json& j, const std::string& where) {
  if (!j.is_number()) bad(where + " must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) bad(where + " is not finite");
  return v;
}

Eigen::Vector3d vec3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) bad(where + " must be an array of 3 numbers");
  return {number(j[0], where + "[0]"), number(j[1], where + "[1]"), number(j[2], where + "[2]")};
}

const json& array(const json& j, const std::string& where) {
  if (!j.is_array()) bad(where + " must be an array");
  return j;
}

std::vector<double> numbers(const json& parent, const char* key, const std::string& where) {
  const std::string name = join(where, key);
  const json& a = array(member(parent, key, where), name);
  std::vector<double> out;
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(number(a[i], name + "[" + std::to_string(i) + "]"));
  return out;
}

std::vector<Eigen::Vector3d> vectors(const json& parent, const char* key, const std::string& where) {
  const std::string name = join(where, key);
  const json& a = array(member(parent, key, where), name);
  std::vector<Eigen::Vector3d> out;
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(vec3(a[i], name + "[" + std::to_string(i) + "]"));
  return out;
}

json to_array(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json to_arrays(const std::vector<Eigen::Vector3d>& vs) {
  json a = json::array();
  for (const auto& v : vs) a.push_back(to_array(v));
  return a;
}

}  // namespace

nlohmann::json Path::to_json() const {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["length"] = length_;
  j["closed"] = closed_;
  j["table_step"] = table_step_;
  if (spline_.knots.empty()) {
    j["spline"] = nullptr;
  } else {
    json sp;
    sp["degree"] = spline_.degree;
    sp["knots"] = spline_.knots;
    sp["control_positions"] = to_arrays(spline_.control_positions);
    sp["control_axes"] = to_arrays(spline_.control_axes);
    sp["u_of_s"] = spline_.u_of_s;
    j["spline"] = std::move(sp);
  }
  json s = json::array(), p = json::array(), t = json::array(), n = json::array();
  for (const Sample& q : samples_) {
    s.push_back(q.s);
    p.push_back(to_array(q.position));
    t.push_back(to_array(q.e_t));
    n.push_back(to_array(q.e_n));
  }
  j["table"] = {{"s", std::move(s)}, {"position", std::move(p)}, {"e_t", std::move(t)}, {"e_n", std::move(n)}};
  return j;
}

Path Path::from_json(const nlohmann::json& j) {
  try {
    if (!j.is_object()) bad("the file does not hold a JSON object");
    const json& format = member(j, "format", "");
    if (!format.is_string() || format.get<std::string>() != kFormat) {
      bad(std::string("'format' must be \"") + kFormat + "\"");
    }
    const json& version = member(j, "version", "");
    if (!version.is_number_integer()) bad("'version' must be an integer");
    if (version.get<long>() != kVersion) {
      bad("unsupported format version " + std::to_string(version.get<long>()) +
          " (this program reads version " + std::to_string(kVersion) + ")");
    }
    const double length = number(member(j, "length", ""), "length");
    const json& closed_j = member(j, "closed", "");
    if (!closed_j.is_boolean()) bad("closed must be true or false");
    const bool closed = closed_j.get<bool>();
    const double table_step = number(member(j, "table_step", ""), "table_step");

    // The table.
    const json& table = member(j, "table", "");
    const std::vector<double> s = numbers(table, "s", "table");
    const std::vector<Eigen::Vector3d> position = vectors(table, "position", "table");
    const std::vector<Eigen::Vector3d> e_t = vectors(table, "e_t", "table");
    const std::vector<Eigen::Vector3d> e_n = vectors(table, "e_n", "table");
    if (position.size() != s.size() || e_t.size() != s.size() || e_n.size() != s.size()) {
      bad("table arrays differ in size: s " + std::to_string(s.size()) + ", position " +
          std::to_string(position.size()) + ", e_t " + std::to_string(e_t.size()) + ", e_n " +
          std::to_string(e_n.size()));
    }
    std::vector<Sample> samples(s.size());
    for (std::size_t k = 0; k < s.size(); ++k) samples[k] = Sample{s[k], position[k], e_t[k], e_n[k]};
    Path path = from_samples(std::move(samples), closed);
    if (!(std::abs(path.length_ - length) <= 1e-9 * length)) {
      bad(fmt("length %.12g m does not match the table, which ends at s = %.12g m", length, path.length_));
    }
    if (!(std::abs(path.table_step_ - table_step) <= 1e-9 * table_step)) {
      bad(fmt("table_step %.12g m does not match the table's spacing %.12g m", table_step, path.table_step_));
    }

    // The spline, if any, must describe the same curve.
    const json& spline_j = member(j, "spline", "");
    if (!spline_j.is_null()) {
      Spline sp;
      const json& degree = member(spline_j, "degree", "spline");
      if (!degree.is_number_integer()) bad("spline.degree must be an integer");
      sp.degree = degree.get<int>();
      sp.knots = numbers(spline_j, "knots", "spline");
      sp.control_positions = vectors(spline_j, "control_positions", "spline");
      sp.control_axes = vectors(spline_j, "control_axes", "spline");
      sp.u_of_s = numbers(spline_j, "u_of_s", "spline");
      if (sp.u_of_s.size() < 2) bad("spline.u_of_s needs at least 2 entries");
      detail::check_spline(sp, closed);
      detail::check_arc_length(sp, length);
      const detail::Curve curve(sp);
      const std::size_t m = sp.u_of_s.size();
      for (std::size_t k = 0; k < m; ++k) {
        const double sk = length * static_cast<double>(k) / static_cast<double>(m - 1);
        Eigen::Vector3d p;
        curve.evaluate(sp.u_of_s[k], &p, nullptr, nullptr);
        const double off = (p - path.position(sk)).norm();
        if (!(off <= kTableOnSplineTolerance)) {
          bad(fmt("the table and the spline describe different curves: %.3g m apart at s = %.6f m", off, sk));
        }
      }
      path.spline_ = std::move(sp);
    }
    return path;
  } catch (const PathError& e) {
    throw PathError(std::string("path file: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw PathError(std::string("path file: ") + e.what());
  }
}

}  // namespace avf::path
