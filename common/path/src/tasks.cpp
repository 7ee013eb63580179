#include "avf/path/tasks.hpp"

#include <cmath>

#include "avf/core/config.hpp"

namespace avf::path {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

[[noreturn]] void bad(const fs::path& file, const std::string& what) {
  throw PathError(file.string() + ": " + what);
}

json read(const fs::path& file) {
  try {
    return config::read_json_file(file);
  } catch (const config::ConfigError& e) {
    throw PathError(e.what());
  }
}

double number(const json& j, const char* key, const fs::path& file) {
  if (!j.contains(key) || !j[key].is_number() || !std::isfinite(j[key].get<double>())) {
    bad(file, std::string("'") + key + "' must be a finite number");
  }
  return j[key].get<double>();
}

Eigen::Vector3d vec3(const json& j, const char* key, const fs::path& file) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3) {
    bad(file, std::string("'") + key + "' must be an array of 3 numbers");
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[key][i].is_number()) bad(file, std::string("'") + key + "' must hold numbers");
    v[i] = j[key][i].get<double>();
  }
  if (!v.allFinite()) bad(file, std::string("'") + key + "' is not finite");
  return v;
}

// The polyline with every interior corner replaced by a circular fillet of `radius`,
// sampled every `step`, ending `end_gap` short of the last vertex.
std::vector<Eigen::Vector2d> filleted(const std::vector<Eigen::Vector2d>& pts, double radius,
                                      double end_gap, double step, const fs::path& file) {
  const std::size_t n = pts.size();
  std::vector<Eigen::Vector2d> dirs(n - 1);
  std::vector<double> lens(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Eigen::Vector2d d = pts[i + 1] - pts[i];
    lens[i] = d.norm();
    if (lens[i] < 1e-6) bad(file, "polyline: vertices " + std::to_string(i) + " and " + std::to_string(i + 1) + " coincide");
    dirs[i] = d / lens[i];
  }
  std::vector<double> trim(n, 0.0);  // tangent length of the fillet at each vertex
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double turn = std::acos(std::clamp(dirs[i - 1].dot(dirs[i]), -1.0, 1.0));
    if (turn > M_PI - 1e-3) bad(file, "polyline: the curve reverses on itself at vertex " + std::to_string(i));
    trim[i] = radius * std::tan(turn / 2);
  }
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (trim[i] + trim[i + 1] > lens[i]) {
      bad(file, "corner_radius too large for polyline segment " + std::to_string(i));
    }
  }
  if (end_gap >= lens[n - 2] - trim[n - 2]) bad(file, "end_gap longer than the last segment");

  std::vector<Eigen::Vector2d> out;
  auto line = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const double len = (b - a).norm();
    const int k = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int j = 0; j < k; ++j) out.push_back(a + (b - a) * (static_cast<double>(j) / k));
  };
  Eigen::Vector2d cursor = pts[0];
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector2d a = pts[i] - trim[i] * dirs[i - 1];
    const Eigen::Vector2d b = pts[i] + trim[i] * dirs[i];
    line(cursor, a);
    const double cross = dirs[i - 1].x() * dirs[i].y() - dirs[i - 1].y() * dirs[i].x();
    const double side = cross > 0 ? 1.0 : -1.0;  // left turn: centre on the left
    const Eigen::Vector2d normal(-dirs[i - 1].y() * side, dirs[i - 1].x() * side);
    const Eigen::Vector2d centre = a + radius * normal;
    const double turn = std::acos(std::clamp(dirs[i - 1].dot(dirs[i]), -1.0, 1.0));
    const int k = std::max(2, static_cast<int>(std::ceil(radius * turn / step)));
    const Eigen::Vector2d r0 = a - centre;
    for (int j = 0; j < k; ++j) {
      const double ang = side * turn * j / k;
      out.push_back(centre + Eigen::Vector2d(std::cos(ang) * r0.x() - std::sin(ang) * r0.y(),
                                             std::sin(ang) * r0.x() + std::cos(ang) * r0.y()));
    }
    cursor = b;
  }
  const Eigen::Vector2d end = pts[n - 1] - end_gap * dirs[n - 2];
  line(cursor, end);
  out.push_back(end);
  return out;
}

}  // namespace

const char* to_string(SegmentKind k) {
  switch (k) {
    case SegmentKind::kTrace: return "trace";
    case SegmentKind::kMark: return "mark";
    case SegmentKind::kTransit: return "transit";
  }
  return "?";
}

TaskDefinition load_task(const fs::path& file) {
  const json task = read(file);
  TaskDefinition def;
  if (!task.contains("task") || !task["task"].is_number_integer() || task["task"].get<int>() < 1 ||
      task["task"].get<int>() > 3) {
    bad(file, "'task' must be 1, 2 or 3");
  }
  def.task = task["task"].get<int>();
  def.name = task.value("name", "task " + std::to_string(def.task));
  if (!task.contains("curve") || !task["curve"].is_string()) bad(file, "'curve' must name a curve file");
  const fs::path curve_file = file.parent_path() / task["curve"].get<std::string>();
  const json curve = read(curve_file);
  def.curve_name = curve.value("name", curve_file.stem().string());

  if (!curve.contains("plane") || !curve["plane"].is_object()) bad(curve_file, "'plane' missing");
  def.plane.origin = vec3(curve["plane"], "origin", curve_file);
  def.plane.normal = vec3(curve["plane"], "normal", curve_file);
  Eigen::Vector3d u = vec3(curve["plane"], "u_axis", curve_file);
  if (def.plane.normal.norm() < 1e-9) bad(curve_file, "plane.normal has zero length");
  def.plane.normal.normalize();
  u -= u.dot(def.plane.normal) * def.plane.normal;
  if (u.norm() < 1e-9) bad(curve_file, "plane.u_axis is parallel to plane.normal");
  def.plane.u = u.normalized();
  def.plane.v = def.plane.normal.cross(def.plane.u);
  def.trocar = vec3(curve, "trocar", curve_file);
  if ((def.trocar - def.plane.origin).dot(def.plane.normal) <= 0) {
    bad(curve_file, "the trocar must lie above the drawing plane (on the side of its normal)");
  }

  if (!curve.contains("polyline") || !curve["polyline"].is_array() || curve["polyline"].size() < 2) {
    bad(curve_file, "'polyline' must hold at least 2 [u, v] points");
  }
  std::vector<Eigen::Vector2d> pts;
  for (const auto& p : curve["polyline"]) {
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
      bad(curve_file, "every polyline point must be [u, v]");
    }
    pts.emplace_back(p[0].get<double>(), p[1].get<double>());
    if (!pts.back().allFinite()) bad(curve_file, "polyline point not finite");
  }
  const double radius = number(curve, "corner_radius", curve_file);
  const double gap = curve.value("end_gap", 0.0);
  const double step = number(curve, "sample_step", curve_file);
  if (!(radius > 0) || !(step > 0) || gap < 0) bad(curve_file, "corner_radius and sample_step must be > 0, end_gap >= 0");
  const auto plane_pts = filleted(pts, radius, gap, step, curve_file);

  // The curve as a demonstration: the tool axis points from the trocar to the tip, as a
  // real tool through that trocar would; 1 ms between samples.
  def.demonstration.reserve(plane_pts.size());
  for (std::size_t k = 0; k < plane_pts.size(); ++k) {
    const Eigen::Vector3d tip = def.plane.to_base(plane_pts[k].x(), plane_pts[k].y());
    def.demonstration.push_back({k * 1e-3, tip, (tip - def.trocar).normalized()});
  }
  FitOptions fit;
  fit.resample_step = step;
  // Control points every two samples: the 3 mm corners are followed, not cut.
  fit.smoothing_length = 2 * step;
  def.path = Path::fit(def.demonstration, fit);
  const double length = def.path.length();

  const std::string sequence = task.value("sequence", "");
  if (sequence != "trace" && sequence != "targets" && sequence != "alternate") {
    bad(file, "'sequence' must be trace, targets or alternate");
  }
  if (sequence != "trace") {
    if (!task.contains("targets") || !task["targets"].is_object()) bad(file, "'targets' missing");
    const auto& t = task["targets"];
    if (!t.contains("count") || !t["count"].is_number_integer() || t["count"].get<int>() < 2) {
      bad(file, "targets.count must be an integer >= 2");
    }
    const int count = t["count"].get<int>();
    const double r = number(t, "radius", file);
    const double margin = number(t, "margin", file);
    if (!(r > 0) || margin < 0 || 2 * margin >= length) bad(file, "targets.radius > 0 and 0 <= margin < length / 2");
    for (int k = 0; k < count; ++k) {
      const double s = margin + k * (length - 2 * margin) / (count - 1);
      def.targets.push_back({s, def.path.position(s), r});
    }
  }
  if (sequence == "trace") {
    def.segments.push_back({SegmentKind::kTrace, 0.0, length, -1});
  } else if (sequence == "targets") {
    for (int k = 0; k < static_cast<int>(def.targets.size()); ++k) {
      def.segments.push_back({SegmentKind::kMark, def.targets[k].s, def.targets[k].s, k});
    }
  } else {
    const double frac = task.value("trace_fraction", 0.5);
    if (!(frac > 0 && frac < 1)) bad(file, "trace_fraction must lie in (0, 1)");
    for (int k = 0; k < static_cast<int>(def.targets.size()); ++k) {
      const double s = def.targets[k].s;
      def.segments.push_back({SegmentKind::kMark, s, s, k});
      if (k + 1 < static_cast<int>(def.targets.size())) {
        const double next = def.targets[k + 1].s;
        def.segments.push_back({SegmentKind::kTrace, s, s + frac * (next - s), -1});
        def.segments.push_back({SegmentKind::kTransit, s + frac * (next - s), next, k + 1});
      }
    }
  }
  return def;
}

}  // namespace avf::path
