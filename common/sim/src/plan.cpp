#include "avf/sim/plan.hpp"

#include <algorithm>

namespace avf::sim {

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kIdle: return "idle";
    case Phase::kMove: return "move";
    case Phase::kTouchDown: return "touch-down";
    case Phase::kTrace: return "trace";
    case Phase::kHoverTrace: return "hover";
    case Phase::kMark: return "mark";
    case Phase::kCoContract: return "co-contract";
    case Phase::kDone: return "done";
  }
  return "?";
}

int aimed_target(const Step& step) {
  const bool aims = step.phase == Phase::kMove || step.phase == Phase::kTouchDown || step.phase == Phase::kMark;
  return aims && step.target >= 0 ? step.target : -1;
}

namespace {

// Builds one task's steps; `at` is the base point the next move starts from.
class Planner {
 public:
  Planner(const path::TaskDefinition& task, const SurgeonParams& p, const Eigen::Vector3d& start,
          std::vector<Step>& steps)
      : task_(task), p_(p), speed_scale_(p.speed_scale()), steps_(steps), at_(start) {}

  void build() {
    const path::Path& path = task_.path;
    const double hover = p_.motion.hover_height;
    steps_.clear();
    steps_.reserve(8 * task_.segments.size() + 8);
    if (task_.task == 1) {
      const bool rev = p_.motion.reverse;
      const double s0 = rev ? path.length() : 0.0, s1 = rev ? 0.0 : path.length();
      const Eigen::Vector3d start = path.position(s0);
      move(-1, -1, at_, above(start, hover), Phase::kMove, false, false);
      move(0, -1, above(start, hover), start, Phase::kTouchDown, false, false);
      trace(0, s0, s1, Phase::kTrace, -1);
      at_ = path.position(s1);
      move(0, -1, at_, above(at_, hover), Phase::kMove, false, false);
      return;
    }
    // Tasks 2 and 3 follow the task's segments.
    for (std::size_t i = 0; i < task_.segments.size(); ++i) {
      const path::Segment& seg = task_.segments[i];
      const int si = static_cast<int>(i);
      switch (seg.kind) {
        case path::SegmentKind::kMark: mark_segment(si, seg); break;
        case path::SegmentKind::kTrace:
          trace(si, seg.s_from, seg.s_to, Phase::kTrace, -1);
          at_ = path.position(seg.s_to);
          break;
        case path::SegmentKind::kTransit: transit_segment(si, seg); break;
      }
    }
    move(-1, -1, at_, above(at_, hover), Phase::kMove, false, false);
  }

 private:
  const path::Target& target(int k) const { return task_.targets[static_cast<std::size_t>(k)]; }
  // The arc length of p's nearest path point (seen from above the paper).
  double path_s(const Eigen::Vector3d& p) const { return task_.path.project_global(task_.plane.project(p)); }
  Eigen::Vector3d above(const Eigen::Vector3d& p, double height) const { return p + height * task_.plane.normal; }

  void move(int segment, int target_index, const Eigen::Vector3d& from, const Eigen::Vector3d& to, Phase phase,
            bool transit, bool relax_near_end) {
    Step st;
    st.phase = phase;
    st.segment = segment;
    st.target = target_index;
    st.from = from;
    st.to = to;
    const double speed = p_.motion.move_speed * speed_scale_ * (phase == Phase::kTouchDown ? 0.5 : 1.0);
    st.duration = std::max(0.3, (to - from).norm() / speed);
    st.transit = transit;
    st.relax_near_end = relax_near_end;
    st.s_from = path_s(from);
    st.s_to = target_index >= 0 ? target(target_index).s : path_s(to);
    steps_.push_back(st);
  }
  void trace(int segment, double s_from, double s_to, Phase phase, int target_index) {
    Step st;
    st.phase = phase;
    st.segment = segment;
    st.target = target_index;
    st.s_from = s_from;
    st.s_to = s_to;
    steps_.push_back(st);
  }
  void mark(int segment, int k, const Eigen::Vector3d& where) {
    Step m;
    m.phase = Phase::kMark;
    m.segment = segment;
    m.target = k;
    m.to = where;
    m.s_from = m.s_to = target(k).s;
    steps_.push_back(m);
  }
  void touch_and_mark(int segment, int k, bool transit) {
    const Eigen::Vector3d c = target(k).centre;
    move(segment, k, at_, c, Phase::kTouchDown, transit, transit);
    mark(segment, k, c);
    at_ = c;
  }

  void mark_segment(int si, const path::Segment& seg) {
    const double hover = p_.motion.hover_height;
    if (at_ != target(seg.target).centre) {
      // Not already there (Task 3 transits end on the target): go above it.
      const Eigen::Vector3d c = target(seg.target).centre;
      if (previous_target_ >= 0 && task_.task == 2) {
        // Task 2: from the previous target along the curve, a little above the paper,
        // inside the fixture's normal corridor (no clutch in this task).
        trace(si, target(previous_target_).s, seg.s_from, Phase::kHoverTrace, seg.target);
      } else {
        move(si, seg.target, at_, above(c, hover), Phase::kMove, false, false);
      }
      at_ = above(c, hover);
      touch_and_mark(si, seg.target, false);
    } else {
      mark(si, seg.target, at_);
    }
    if (task_.task == 2) {
      move(si, seg.target, at_, above(at_, hover), Phase::kMove, false, false);
      at_ = above(at_, hover);
    }
    previous_target_ = seg.target;
  }

  void transit_segment(int si, const path::Segment& seg) {
    // Co-contract on the path, lift beyond the normal corridor, move over the next
    // target (cutting across the curve where it turns), relax on the way down.
    const double lift = p_.motion.transit_height;
    Step c;
    c.phase = Phase::kCoContract;
    c.segment = si;
    c.target = seg.target;
    c.to = at_;
    c.duration = p_.muscle.clutch_lead_s;
    c.transit = true;
    c.s_from = c.s_to = path_s(at_);
    steps_.push_back(c);
    const Eigen::Vector3d t = target(seg.target).centre;
    move(si, seg.target, at_, above(at_, lift), Phase::kMove, true, false);
    move(si, seg.target, above(at_, lift), above(t, lift), Phase::kMove, true, true);
    at_ = above(t, lift);
    touch_and_mark(si, seg.target, true);
    // The next kMark segment finds `at_` on its target and only marks; drop the
    // duplicate mark planned here.
    steps_.pop_back();
    previous_target_ = seg.target;
  }

  const path::TaskDefinition& task_;
  const SurgeonParams& p_;
  const double speed_scale_;
  std::vector<Step>& steps_;
  Eigen::Vector3d at_;
  int previous_target_ = -1;
};

}  // namespace

void plan_task(const path::TaskDefinition& task, const SurgeonParams& params, const Eigen::Vector3d& start,
               std::vector<Step>& steps) {
  Planner(task, params, start, steps).build();
}

}  // namespace avf::sim
