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
//
// Physical checks (docs/robot.md, "Checked on load"), on every link and joint the chain is
// built from (base link, the joints from base to tip, their child links and every fixed
// branch they carry): finite values everywhere; a link with an <inertial> has a mass > 0
// and an inertia whose principal moments are > 0 and satisfy the triangle inequality
// (I1 + I2 >= I3); a moving joint has a <limit> with effort > 0 and velocity > 0, a
// revolute or prismatic joint lower < upper, damping and friction >= 0; the joint-space
// inertia of the chain is positive definite at the reference pose (every joint moves some
// inertia). Every message urdfdom prints while it parses (console_bridge warnings and
// errors; it keeps a link whose inertial it could not read, with a zero one) is an error.
//
// Throws UrdfError, with every problem found, each naming the link or joint, the value and
// the rule; a problem that stops the conversion (missing link, floating/planar joint, tip
// not below base, zero-length axis, a moving branch) is thrown at once.
#pragma once

#include <kdl/chain.hpp>

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace urdf {
class ModelInterface;
}

namespace avf::robot {

// One reason a URDF was refused. `subject` tells which configured name it is about, so a
// caller can report it under the right key (model.urdf, model.base_link, model.tip_link).
struct UrdfProblem {
  enum class Subject { kDocument, kBaseLink, kTipLink };
  Subject subject = Subject::kDocument;
  std::string text;  // printable ASCII: names from the file are escaped
};

class UrdfError : public std::runtime_error {
 public:
  // `source`: the file, shown in what() before the problems (not in their texts).
  explicit UrdfError(std::vector<UrdfProblem> problems, const std::string& source = "");
  const std::vector<UrdfProblem>& problems() const { return problems_; }

 private:
  std::vector<UrdfProblem> problems_;
};

// `text` as printable ASCII, at most `max` characters, any other byte as \xNN: names from a
// URDF in messages.
std::string printable_ascii(std::string_view text, std::size_t max = 240);

// A robot description larger than this is refused before it is parsed (a detailed arm
// is tens of kB; meshes are separate files).
inline constexpr std::size_t kMaxUrdfBytes = 8u << 20;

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

// Parses `urdf_xml`, checks it and builds the chain from `base_link` to `tip_link`.
// Throws UrdfError (also for a document over kMaxUrdfBytes or one urdfdom cannot parse).
UrdfChain urdf_chain_from_string(const std::string& urdf_xml, const std::string& base_link,
                                 const std::string& tip_link);
// The same from a file; an unreadable file is a UrdfError too.
UrdfChain urdf_chain_from_file(const std::string& path, const std::string& base_link,
                               const std::string& tip_link);
// The checks and the conversion on a parsed model (what the two above do after parsing;
// tests and fuzzers hand it models urdfdom would not produce, e.g. with a NaN mass).
UrdfChain urdf_chain_from_model(const urdf::ModelInterface& model, const std::string& base_link,
                                const std::string& tip_link);

}  // namespace avf::robot
