#include "avf/robot/urdf_chain.hpp"

#include "avf/core/utf8.hpp"

#include <console_bridge/console.h>
#include <kdl/chaindynparam.hpp>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string_view>

namespace avf::robot {

namespace {

using Subject = UrdfProblem::Subject;

// Printable ASCII of `text`, at most `max` characters of it; any other byte as \xNN (names
// and parser messages come from the file and may hold anything).
std::string printable(std::string_view text, std::size_t max = 240) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (i == max) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

std::string quoted(const std::string& name) { return "'" + printable(name, 80) + "'"; }

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string triple(double a, double b, double c) { return "(" + num(a) + ", " + num(b) + ", " + num(c) + ")"; }

bool finite(const urdf::Pose& p) {
  return std::isfinite(p.position.x) && std::isfinite(p.position.y) && std::isfinite(p.position.z) &&
         std::isfinite(p.rotation.x) && std::isfinite(p.rotation.y) && std::isfinite(p.rotation.z) &&
         std::isfinite(p.rotation.w);
}

std::string pose_text(const urdf::Pose& p) {
  return "xyz " + triple(p.position.x, p.position.y, p.position.z) + ", quaternion " +
         triple(p.rotation.x, p.rotation.y, p.rotation.z) + " w " + num(p.rotation.w);
}

// What urdfdom prints through console_bridge while it parses, collected instead of printed:
// it reports some defects only there (an <inertial> it cannot read leaves the link with a
// zero inertial and the model "valid"). One collection at a time in the process: the
// handler and the level are console_bridge's globals.
class ParserMessages final : public console_bridge::OutputHandler {
 public:
  ParserMessages() : lock_(mutex()), level_(console_bridge::getLogLevel()) {
    console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_WARN);
    console_bridge::useOutputHandler(this);
  }
  ~ParserMessages() override {
    console_bridge::restorePreviousOutputHandler();
    console_bridge::setLogLevel(level_);
  }
  ParserMessages(const ParserMessages&) = delete;
  ParserMessages& operator=(const ParserMessages&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    // A document of junk can make thousands: keep the first few (the first is the cause).
    if (messages_.size() < kKept) messages_.push_back(printable(text));
    else ++dropped_;
  }
  std::vector<std::string> take() {
    if (dropped_ > 0) messages_.push_back("... and " + std::to_string(dropped_) + " more messages");
    return std::move(messages_);
  }

 private:
  static constexpr std::size_t kKept = 16;
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  console_bridge::LogLevel level_;
  std::vector<std::string> messages_;
  std::size_t dropped_ = 0;
};

// Principal moments may tie the triangle inequality exactly (a thin rod: I1 + I2 = I3 with
// I1 = 0 in the limit; a disc: Ix + Iy = Iz); inertias written to 6 significant digits then
// miss it by about 1e-6 of the trace.
constexpr double kTriangleTolerance = 1e-6;

void check_link(const urdf::Link& link, std::vector<UrdfProblem>& out) {
  if (!link.inertial) return;  // a frame without mass (a tcp) is allowed
  const urdf::Inertial& in = *link.inertial;
  const std::string who = "link " + quoted(link.name) + ": ";
  auto add = [&](const std::string& text) { out.push_back({Subject::kDocument, who + text}); };
  if (!finite(in.origin)) add("inertial origin " + pose_text(in.origin) + " must be finite");
  if (!std::isfinite(in.mass)) add("mass " + num(in.mass) + " must be finite");
  else if (!(in.mass > 0)) add("mass " + num(in.mass) + " kg must be > 0");
  const double value[6] = {in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz};
  const char* name[6] = {"ixx", "iyy", "izz", "ixy", "ixz", "iyz"};
  bool all_finite = true;
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(value[i])) {
      add(std::string("inertia ") + name[i] + " " + num(value[i]) + " must be finite");
      all_finite = false;
    }
  }
  if (!all_finite) return;
  Eigen::Matrix3d inertia;
  inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Eigen::Vector3d moment =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia, Eigen::EigenvaluesOnly).eigenvalues();  // ascending
  const std::string moments = triple(moment(0), moment(1), moment(2));
  if (!(moment(0) > 0)) {
    add("inertia is not positive definite: its principal moments " + moments +
        " kg*m^2 must all be > 0 (a point mass still needs a small inertia)");
  } else if (moment(0) + moment(1) < moment(2) - kTriangleTolerance * moment.sum()) {
    add("inertia breaks the triangle inequality: principal moments " + moments + " kg*m^2, " + num(moment(0)) +
        " + " + num(moment(1)) + " < " + num(moment(2)) +
        " (no body has one principal moment larger than the other two together)");
  }
}

void check_joint(const urdf::Joint& j, std::vector<UrdfProblem>& out) {
  const std::string who = "joint " + quoted(j.name) + ": ";
  auto add = [&](const std::string& text) { out.push_back({Subject::kDocument, who + text}); };
  if (!finite(j.parent_to_joint_origin_transform))
    add("origin " + pose_text(j.parent_to_joint_origin_transform) + " must be finite");
  if (j.type == urdf::Joint::FIXED) return;
  if (!(std::isfinite(j.axis.x) && std::isfinite(j.axis.y) && std::isfinite(j.axis.z)))
    add("axis " + triple(j.axis.x, j.axis.y, j.axis.z) + " must be finite");
  const bool linear = j.type == urdf::Joint::PRISMATIC;
  const char* position_unit = linear ? "m" : "rad";
  const std::string velocity_unit = std::string(position_unit) + "/s";
  const char* effort_unit = linear ? "N" : "N*m";
  if (!j.limits) {
    add("a moving joint needs a <limit> element with effort and velocity (the driver's torque and "
        "velocity limits derive from them)");
  } else {
    const urdf::JointLimits& l = *j.limits;
    if (!std::isfinite(l.effort)) add("effort " + num(l.effort) + " must be finite");
    else if (!(l.effort > 0))
      add("effort " + num(l.effort) + " " + effort_unit + " must be > 0 (the driver limits the joint torque to safety.tau_scale times it)");
    if (!std::isfinite(l.velocity)) add("velocity " + num(l.velocity) + " must be finite");
    else if (!(l.velocity > 0))
      add("velocity " + num(l.velocity) + " " + velocity_unit +
          " must be > 0 (the driver faults above safety.velocity_scale times it)");
    if (j.type != urdf::Joint::CONTINUOUS) {
      if (!std::isfinite(l.lower) || !std::isfinite(l.upper)) {
        add("limits lower " + num(l.lower) + ", upper " + num(l.upper) + " must be finite");
      } else if (l.lower > l.upper) {
        add("lower " + num(l.lower) + " " + position_unit + " is above upper " + num(l.upper) + " " + position_unit);
      } else if (!(l.lower < l.upper)) {
        add("lower " + num(l.lower) + " " + position_unit + " equals upper " + num(l.upper) + " " + position_unit +
            ": the joint has no range (urdfdom takes a missing lower or upper as 0)");
      }
    }
  }
  if (j.dynamics) {
    const double value[2] = {j.dynamics->damping, j.dynamics->friction};
    const char* name[2] = {"damping", "friction"};
    for (int i = 0; i < 2; ++i) {
      if (!std::isfinite(value[i])) add(std::string(name[i]) + " " + num(value[i]) + " must be finite");
      else if (value[i] < 0)
        add(std::string(name[i]) + " " + num(value[i]) + " must be >= 0 (a negative one feeds energy in)");
    }
  }
}

// The joint-space inertia at the reference pose (every joint at 0, moved into its range)
// must be positive definite, else the controller's M^-1 (projectors, force observer) does
// not exist: a joint whose bodies carry no mass (links without <inertial>) gives a zero row.
void check_joint_space_inertia(const UrdfChain& c, std::vector<UrdfProblem>& out) {
  const unsigned n = c.chain.getNrOfJoints();
  KDL::JntArray q(n);
  for (unsigned i = 0; i < n; ++i) {
    const JointInfo& j = c.joints[i];
    q(i) = std::clamp(0.0, std::isfinite(j.lower) ? j.lower : -1.0, std::isfinite(j.upper) ? j.upper : 1.0);
  }
  KDL::ChainDynParam dyn(c.chain, KDL::Vector::Zero());
  KDL::JntSpaceInertiaMatrix mass(n);
  if (dyn.JntToMass(q, mass) < 0 || !mass.data.allFinite()) {
    out.push_back({Subject::kDocument, "the joint-space inertia cannot be evaluated at the reference pose"});
    return;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(mass.data);
  const double largest = eig.eigenvalues()(n - 1);
  const double smallest = eig.eigenvalues()(0);
  // Relative to the largest: rounding leaves ~1e-16 of it on a truly singular matrix.
  if (smallest > 1e-10 * largest && largest > 0) return;
  Eigen::Index along = 0;
  eig.eigenvectors().col(0).cwiseAbs().maxCoeff(&along);
  std::string pose;
  for (unsigned i = 0; i < n; ++i) pose += (i ? ", " : "") + num(q(i));
  out.push_back({Subject::kDocument,
                 "the joint-space inertia at the reference pose q = (" + pose +
                     ") is not positive definite (smallest eigenvalue " + num(smallest) + ", mostly joint " +
                     quoted(c.joints[static_cast<std::size_t>(along)].name) +
                     "): the bodies that joint moves carry no mass or no inertia about its axis"});
}

KDL::Frame to_kdl(const urdf::Pose& p) {
  double x = 0, y = 0, z = 0, w = 1;
  p.rotation.getQuaternion(x, y, z, w);
  return KDL::Frame(KDL::Rotation::Quaternion(x, y, z, w),
                    KDL::Vector(p.position.x, p.position.y, p.position.z));
}

// The link's inertia in the link frame (URDF gives it at the inertial origin).
KDL::RigidBodyInertia link_inertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  const KDL::RotationalInertia at_com(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz);
  return to_kdl(in.origin) * KDL::RigidBodyInertia(in.mass, KDL::Vector::Zero(), at_com);
}

// The link's inertia plus that of every branch hanging off it through fixed joints
// (not `skip`, the next joint of the chain), in the link frame. A moving joint on such a
// branch cannot be represented by a serial chain: rejected.
// Checks each link and fixed joint it visits into `problems`.
// `met`: every link visited so far. urdfdom accepts a joint whose child is its own parent
// (or any loop of links) and keeps a link that is the child of two joints among the
// children of both: a link met twice is refused, else the walk would never end.
void meet(const urdf::Link& link, std::set<std::string>& met) {
  if (!met.insert(link.name).second) {
    throw UrdfError({{Subject::kDocument, "link " + quoted(link.name) +
                                              " is met twice walking the URDF tree: its joints form a loop or "
                                              "it is the child of two joints (a URDF must be a tree)"}});
  }
}

KDL::RigidBodyInertia with_fixed_branches(const urdf::Link& link, const urdf::Joint* skip,
                                          std::vector<UrdfProblem>& problems, std::set<std::string>& met) {
  meet(link, met);
  check_link(link, problems);
  KDL::RigidBodyInertia total = link_inertia(link);
  for (std::size_t i = 0; i < link.child_joints.size(); ++i) {
    const urdf::Joint& j = *link.child_joints[i];
    if (&j == skip) continue;
    if (j.type != urdf::Joint::FIXED) {
      throw UrdfError({{Subject::kDocument, "moving joint " + quoted(j.name) + " branches off the chain at link " +
                                                quoted(link.name) + " (a serial chain cannot carry it)"}});
    }
    check_joint(j, problems);
    total = total + to_kdl(j.parent_to_joint_origin_transform) *
                        with_fixed_branches(*link.child_links[i], nullptr, problems, met);
  }
  return total;
}

struct PendingSegment {
  std::string link;
  KDL::Joint joint;
  KDL::Frame tip;                 // tip frame in the segment's root frame at q = 0
  KDL::RigidBodyInertia inertia;  // in the tip frame
};

}  // namespace

std::string printable_ascii(std::string_view text, std::size_t max) { return printable(text, max); }

UrdfError::UrdfError(std::vector<UrdfProblem> problems, const std::string& source)
    : std::runtime_error([&] {
        std::string what = "urdf: " + (source.empty() ? std::string() : printable(source, 400) + ": ");
        for (std::size_t i = 0; i < problems.size(); ++i) what += (i ? "; " : "") + problems[i].text;
        return what;
      }()),
      problems_(std::move(problems)) {}

UrdfChain urdf_chain_from_model(const urdf::ModelInterface& model, const std::string& base_link,
                                const std::string& tip_link) {
  std::vector<UrdfProblem> missing;
  if (!model.getLink(base_link))
    missing.push_back({Subject::kBaseLink, "base link " + quoted(base_link) + ": no link of that name in the URDF"});
  if (!model.getLink(tip_link))
    missing.push_back({Subject::kTipLink, "tip link " + quoted(tip_link) + ": no link of that name in the URDF"});
  if (!missing.empty()) throw UrdfError(std::move(missing));

  // Walk up from the tip to the base, then convert top-down.
  std::vector<urdf::JointConstSharedPtr> joints_down;
  std::set<std::string> met;
  for (urdf::LinkConstSharedPtr link = model.getLink(tip_link); link->name != base_link;) {
    meet(*link, met);
    const urdf::JointConstSharedPtr j = link->parent_joint;
    if (!j) {
      throw UrdfError({{Subject::kTipLink, "tip link " + quoted(tip_link) + " is not below base link " +
                                               quoted(base_link) + " in the URDF tree"}});
    }
    joints_down.push_back(j);
    link = model.getLink(j->parent_link_name);
  }
  std::reverse(joints_down.begin(), joints_down.end());
  // The conversion below meets each of these links again, and their fixed branches.
  met = {base_link};

  std::vector<UrdfProblem> problems;
  check_link(*model.getLink(base_link), problems);  // carried by nothing, but a mass < 0 is still wrong

  UrdfChain out;
  out.base_link = base_link;
  out.tip_link = tip_link;
  std::vector<PendingSegment> segments;
  KDL::Frame pending = KDL::Frame::Identity();  // child frame relative to the last tip

  for (std::size_t index = 0; index < joints_down.size(); ++index) {
    const urdf::JointConstSharedPtr& j = joints_down[index];
    const urdf::LinkConstSharedPtr child = model.getLink(j->child_link_name);
    const urdf::Joint* next = index + 1 < joints_down.size() ? joints_down[index + 1].get() : nullptr;
    check_joint(*j, problems);
    // Fixed branches off the chain (also below the tip) are carried by the link.
    const KDL::RigidBodyInertia child_inertia = with_fixed_branches(*child, next, problems, met);
    const KDL::Frame origin = pending * to_kdl(j->parent_to_joint_origin_transform);
    if (j->type == urdf::Joint::FIXED) {
      if (!segments.empty()) {
        // Fold the child's inertia into the last moving segment (its tip frame).
        segments.back().inertia = segments.back().inertia + origin * child_inertia;
      }
      pending = origin;
      continue;
    }
    const bool revolute = j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS;
    if (!revolute && j->type != urdf::Joint::PRISMATIC) {
      throw UrdfError({{Subject::kDocument,
                        "joint " + quoted(j->name) + " is neither revolute, continuous, prismatic nor fixed"}});
    }
    KDL::Vector axis(j->axis.x, j->axis.y, j->axis.z);
    if (!(axis.Norm() >= 1e-9)) {
      throw UrdfError({{Subject::kDocument,
                        "joint " + quoted(j->name) + ": axis " + triple(j->axis.x, j->axis.y, j->axis.z) +
                            " must be a finite, non-zero direction"}});
    }
    axis.Normalize();
    const KDL::Vector axis_in_root = origin.M * axis;
    const KDL::Joint kdl_joint(j->name, origin.p, axis_in_root,
                               revolute ? KDL::Joint::RotAxis : KDL::Joint::TransAxis);
    segments.push_back({child->name, kdl_joint, origin, child_inertia});
    pending = KDL::Frame::Identity();

    JointInfo info;
    info.name = j->name;
    info.prismatic = !revolute;
    if (j->type == urdf::Joint::CONTINUOUS || !j->limits) {
      info.lower = -std::numeric_limits<double>::infinity();
      info.upper = std::numeric_limits<double>::infinity();
    } else {
      info.lower = j->limits->lower;
      info.upper = j->limits->upper;
    }
    if (j->limits) {
      info.velocity = j->limits->velocity;
      info.effort = j->limits->effort;
    }
    if (j->dynamics) {
      info.damping = j->dynamics->damping;
      info.friction = j->dynamics->friction;
    }
    out.joints.push_back(info);
  }
  if (segments.empty()) {
    throw UrdfError({{Subject::kTipLink,
                      "no moving joint between base link " + quoted(base_link) + " and tip link " + quoted(tip_link)}});
  }
  // Trailing fixed joints: the last segment's tip moves to the tip link, its inertia
  // (already including the folded children) is re-expressed there.
  segments.back().inertia = pending.Inverse() * segments.back().inertia;
  segments.back().tip = segments.back().tip * pending;
  segments.back().link = tip_link;

  for (const PendingSegment& s : segments) {
    out.chain.addSegment(KDL::Segment(s.link, s.joint, s.tip, s.inertia));
    out.segment_links.push_back(s.link);
  }
  // The inertia of the whole chain only once every body's own is sound.
  if (problems.empty()) check_joint_space_inertia(out, problems);
  if (!problems.empty()) throw UrdfError(std::move(problems));
  return out;
}

UrdfChain urdf_chain_from_string(const std::string& urdf_xml, const std::string& base_link,
                                 const std::string& tip_link) {
  if (urdf_xml.size() > kMaxUrdfBytes) {
    throw UrdfError({{Subject::kDocument, "the document is " + std::to_string(urdf_xml.size()) +
                                              " bytes, more than the " + std::to_string(kMaxUrdfBytes >> 20) +
                                              " MiB a robot description may have"}});
  }
  // TinyXML trusts a UTF-8 lead byte and can read past the end of the text when one
  // ends it (docs/reliability.md, finding 11): only well-formed UTF-8 reaches urdfdom.
  if (const auto bad = first_utf8_error(urdf_xml)) {
    throw UrdfError({{Subject::kDocument, "the document is not UTF-8 text: at byte offset " +
                                              std::to_string(bad->offset) + ", " + bad->reason}});
  }
  urdf::ModelInterfaceSharedPtr model;
  std::vector<UrdfProblem> problems;
  {
    ParserMessages messages;
    model = urdf::parseURDF(urdf_xml);
    for (std::string& m : messages.take()) problems.push_back({Subject::kDocument, "urdfdom: " + m});
  }
  if (!model) {
    problems.insert(problems.begin(), {Subject::kDocument, "the document does not parse as a URDF model"});
    throw UrdfError(std::move(problems));
  }
  try {
    UrdfChain chain = urdf_chain_from_model(*model, base_link, tip_link);
    if (problems.empty()) return chain;
  } catch (const UrdfError& e) {
    problems.insert(problems.end(), e.problems().begin(), e.problems().end());
  }
  throw UrdfError(std::move(problems));
}

UrdfChain urdf_chain_from_file(const std::string& path, const std::string& base_link,
                               const std::string& tip_link) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UrdfError({{Subject::kDocument, std::string("cannot read the file: ") + std::strerror(errno)}}, path);
  const std::string too_large =
      "the file is larger than the " + std::to_string(kMaxUrdfBytes >> 20) + " MiB a robot description may have";
  std::error_code ec;
  if (const auto size = std::filesystem::file_size(path, ec); !ec && size > kMaxUrdfBytes)
    throw UrdfError({{Subject::kDocument, too_large}}, path);
  // Bounded also when the size is unknown (a pipe) or grows while it is read.
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxUrdfBytes) throw UrdfError({{Subject::kDocument, too_large}}, path);
  }
  if (in.bad()) throw UrdfError({{Subject::kDocument, "the file cannot be read to its end"}}, path);
  try {
    return urdf_chain_from_string(text, base_link, tip_link);
  } catch (const UrdfError& e) {
    throw UrdfError(e.problems(), path);
  }
}

}  // namespace avf::robot
