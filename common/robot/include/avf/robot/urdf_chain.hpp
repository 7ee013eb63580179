// URDF -> KDL chain, our own small converter on urdfdom (kdl_parser is not used: on
// Debian it pulls in ROS 1 packages).
//
// Conversion (the same convention as a URDF tree walk in kdl_parser):
//   * one KDL segment per moving joint (revolute, continuous, prismatic); the joint sits
//     at the joint origin expressed in the parent segment's tip frame, its axis rotated
//     into that frame; the segment's tip frame is the child link frame;
//   * fixed joints are folded: the child's inertia is moved into the previous segment's
//     tip frame and added; a fixed joint after the last moving joint (e.g. `tcp`) moves
//     the last segment's tip frame there (its inertia re-expressed in the new tip frame);
//     fixed links before the first moving joint are part of the base (their mass does
//     not move and is dropped) and only shift the first joint;
//   * link inertias: URDF gives them at the inertial origin (COM, rotated frame); they
//     become KDL RigidBodyInertia in the segment tip (= link) frame.
// Throws std::runtime_error with the offending names for anything it cannot convert
// (missing link, floating/planar joint, tip not below base, zero-length axis).
#pragma once

#include <kdl/chain.hpp>

#include <string>
#include <vector>

namespace avf::robot {

struct JointInfo {
  std::string name;
  bool prismatic = false;
  double lower = 0, upper = 0;      // position limits [rad or m] (continuous: +-inf)
  double velocity = 0;              // |qdot| limit [rad/s or m/s] (0: none given)
  double effort = 0;                // |tau| limit [N*m or N] (0: none given)
  double damping = 0;               // viscous [N*m*s/rad or N*s/m]
  double friction = 0;              // Coulomb [N*m or N]
};

struct UrdfChain {
  KDL::Chain chain;
  std::vector<JointInfo> joints;           // in chain order, one per moving joint
  std::vector<std::string> segment_links;  // child link of each segment (after folding)
  std::string base_link, tip_link;
};

// Parses `urdf_xml` and builds the chain from `base_link` to `tip_link`.
UrdfChain urdf_chain_from_string(const std::string& urdf_xml, const std::string& base_link,
                                 const std::string& tip_link);
UrdfChain urdf_chain_from_file(const std::string& path, const std::string& base_link,
                               const std::string& tip_link);

}  // namespace avf::robot
