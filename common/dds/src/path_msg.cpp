#include "avf/dds/path_msg.hpp"

#include "avf/core/periodic_loop.hpp"

namespace avf::dds {

namespace {
std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }
constexpr std::size_t kMaxSamples = 16384;
constexpr std::size_t kMaxKnots = 8192;
constexpr std::size_t kMaxControlPoints = 8188;
}  // namespace

void path_to_msg(const path::Path& path, msg::Path& out) {
  const auto& sp = path.spline();
  if (path.samples().size() > kMaxSamples || sp.knots.size() > kMaxKnots ||
      sp.control_positions.size() > kMaxControlPoints || sp.u_of_s.size() > kMaxKnots) {
    throw path::PathError("path too large for the Path message (" +
                          std::to_string(path.samples().size()) + " samples, at most " +
                          std::to_string(kMaxSamples) + "): use a larger table_step");
  }
  out.length(path.length());
  out.closed(path.closed());
  out.degree(static_cast<std::uint32_t>(sp.degree));
  out.knots(sp.knots);
  out.control_points().resize(sp.control_positions.size());
  for (std::size_t i = 0; i < sp.control_positions.size(); ++i) {
    out.control_points()[i].position(arr(sp.control_positions[i]));
    out.control_points()[i].axis(arr(i < sp.control_axes.size() ? sp.control_axes[i]
                                                                 : Eigen::Vector3d::Zero()));
  }
  out.u_of_s(sp.u_of_s);
  out.sample_step(path.table_step());
  out.samples().resize(path.samples().size());
  for (std::size_t i = 0; i < path.samples().size(); ++i) {
    const auto& s = path.samples()[i];
    auto& m = out.samples()[i];
    m.s(s.s);
    m.position(arr(s.position));
    m.e_t(arr(s.e_t));
    m.e_n(arr(s.e_n));
  }
}

path::Path path_from_msg(const msg::Path& in) {
  if (in.samples().size() < 2) {
    throw path::PathError("path message has " + std::to_string(in.samples().size()) +
                          " samples, at least 2 are needed");
  }
  std::vector<path::Path::Sample> samples(in.samples().size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& m = in.samples()[i];
    samples[i] = {m.s(), vec(m.position()), vec(m.e_t()), vec(m.e_n())};
  }
  return path::Path::from_samples(std::move(samples), in.closed());
}

bool active_path_to_msg(const path::ActivePath& a, msg::Path& m, std::string& error) {
  m = msg::Path();
  m.stamp_ns(wall_clock_ns());
  m.version(a.version);
  if (a.id.empty()) return true;
  try {
    if (!a.path) throw path::PathError(a.error);
    path_to_msg(*a.path, m);  // throws if the path does not fit the message
    m.path_id(a.id);
    m.name(a.name.substr(0, 127));
    return true;
  } catch (const std::exception& e) {
    error = e.what();
    m = msg::Path();
    m.version(a.version);
    return false;
  }
}

void index_to_msg(const path::LibraryIndex& index, msg::PathLibraryIndex& idx) {
  idx = msg::PathLibraryIndex();
  idx.stamp_ns(wall_clock_ns());
  idx.active_id(index.active_id);
  idx.active_version(index.active_version);
  idx.recording(index.recording);
  for (const auto& r : index.entries) {
    if (idx.entries().size() >= 256) break;  // the sequence's bound
    msg::PathEntry e;
    e.path_id(r.id);
    e.name(r.name.substr(0, 127));
    e.created(r.created);
    e.length(r.length);
    e.has_demonstration(r.has_demonstration);
    idx.entries().push_back(e);
  }
}

std::optional<path::LibraryCommand> library_command_from_msg(const msg::SessionCommand& c) {
  using Kind = path::LibraryCommand::Kind;
  Kind kind;
  switch (c.kind()) {
    case msg::COMMAND_PATH_RECORD_START: kind = Kind::kRecordStart; break;
    case msg::COMMAND_PATH_RECORD_STOP: kind = Kind::kRecordStop; break;
    case msg::COMMAND_PATH_SELECT: kind = Kind::kSelect; break;
    case msg::COMMAND_PATH_DELETE: kind = Kind::kDelete; break;
    case msg::COMMAND_PATH_IMPORT: kind = Kind::kImport; break;
    default: return std::nullopt;  // not path-server's
  }
  return path::LibraryCommand{kind, c.text()};
}

}  // namespace avf::dds
