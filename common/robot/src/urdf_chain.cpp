#include "avf/robot/urdf_chain.hpp"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace avf::robot {

namespace {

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
KDL::RigidBodyInertia with_fixed_branches(const urdf::Link& link, const urdf::Joint* skip) {
  KDL::RigidBodyInertia total = link_inertia(link);
  for (std::size_t i = 0; i < link.child_joints.size(); ++i) {
    const urdf::Joint& j = *link.child_joints[i];
    if (&j == skip) continue;
    if (j.type != urdf::Joint::FIXED) {
      throw std::runtime_error("urdf: moving joint '" + j.name + "' branches off the chain at link '" +
                               link.name + "'");
    }
    total = total + to_kdl(j.parent_to_joint_origin_transform) *
                        with_fixed_branches(*link.child_links[i], nullptr);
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

UrdfChain urdf_chain_from_string(const std::string& urdf_xml, const std::string& base_link,
                                 const std::string& tip_link) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) throw std::runtime_error("urdf: the document does not parse as a URDF model");
  if (!model->getLink(base_link)) throw std::runtime_error("urdf: no link '" + base_link + "'");
  if (!model->getLink(tip_link)) throw std::runtime_error("urdf: no link '" + tip_link + "'");

  // Walk up from the tip to the base, then convert top-down.
  std::vector<urdf::JointConstSharedPtr> joints_down;
  for (urdf::LinkConstSharedPtr link = model->getLink(tip_link); link->name != base_link;) {
    const urdf::JointConstSharedPtr j = link->parent_joint;
    if (!j) {
      throw std::runtime_error("urdf: tip '" + tip_link + "' is not below base '" + base_link + "'");
    }
    joints_down.push_back(j);
    link = model->getLink(j->parent_link_name);
  }
  std::reverse(joints_down.begin(), joints_down.end());

  UrdfChain out;
  out.base_link = base_link;
  out.tip_link = tip_link;
  std::vector<PendingSegment> segments;
  KDL::Frame pending = KDL::Frame::Identity();  // child frame relative to the last tip

  for (std::size_t index = 0; index < joints_down.size(); ++index) {
    const urdf::JointConstSharedPtr& j = joints_down[index];
    const urdf::LinkConstSharedPtr child = model->getLink(j->child_link_name);
    const urdf::Joint* next = index + 1 < joints_down.size() ? joints_down[index + 1].get() : nullptr;
    // Fixed branches off the chain (also below the tip) are carried by the link.
    const KDL::RigidBodyInertia child_inertia = with_fixed_branches(*child, next);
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
      throw std::runtime_error("urdf: joint '" + j->name + "' is neither revolute, prismatic nor fixed");
    }
    KDL::Vector axis(j->axis.x, j->axis.y, j->axis.z);
    if (axis.Norm() < 1e-9) throw std::runtime_error("urdf: joint '" + j->name + "' has a zero axis");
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
    throw std::runtime_error("urdf: no moving joint between '" + base_link + "' and '" + tip_link + "'");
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
  return out;
}

UrdfChain urdf_chain_from_file(const std::string& path, const std::string& base_link,
                               const std::string& tip_link) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("urdf: cannot read '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return urdf_chain_from_string(buffer.str(), base_link, tip_link);
}

}  // namespace avf::robot
