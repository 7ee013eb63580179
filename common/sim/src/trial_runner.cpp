#include "avf/sim/trial_runner.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace avf::sim {

std::array<path::TaskDefinition, 3> load_tasks(const std::filesystem::path& dir) {
  std::array<path::TaskDefinition, 3> tasks;
  for (int k = 1; k <= 3; ++k) {
    try {
      tasks[static_cast<std::size_t>(k - 1)] = path::load_task(dir / ("task" + std::to_string(k) + ".json"));
    } catch (const path::PathError& e) {
      throw config::ConfigError("sim_operator", {{"sim_operator.tasks_dir", e.what()}});
    }
  }
  return tasks;
}

void TrialRunner::configure(const OperatorParams& params, std::array<path::TaskDefinition, 3> tasks) {
  p_ = params;
  tasks_ = std::move(tasks);
  sp_ = p_.surgeon;
  surgeon_.configure(sp_);
  pedal_period_ns_ = static_cast<std::int64_t>(p_.pedal_period_s * 1e9);
  current_ = {};
  starting_ = Start::kNone;
  ticks_ = 0;
  reported_done_ = false;
  pedal_out_ = false;
  next_pedal_ns_ = next_drive_ns_ = mvc_until_ns_ = 0;
  mvc_command_ = 0;
}

void TrialRunner::start_task(const SurgeonInput& measured) {
  sp_.seed = current_.seed;
  sp_.skill = current_.skill;
  surgeon_.configure(sp_);  // validated at start-up; only seed and skill change
  surgeon_.start(tasks_[static_cast<std::size_t>(current_.task - 1)], measured);
  reported_done_ = false;
  starting_ = Start::kNone;
}

void TrialRunner::update(const TrialTick& in, TrialTickOutput& out) {
  out = TrialTickOutput{};
  // On robot-driver's stamps, continued across its restarts (continued_clock.hpp).
  SurgeonInput s = in.state;
  s.stamp_ns = clock_.continue_stamp(in.state.stamp_ns);
  if (in.request != nullptr) {
    const TrialRequest& r = *in.request;
    const bool was_active = current_.active;
    current_ = r;
    if (r.active && !was_active && r.task >= 1 && r.task <= 3) {
      if (p_.reset_robot) {
        starting_ = Start::kAwaitReset;
        resets_seen_ = in.pose_resets;
        out.reset_wanted = true;
      } else {
        start_task(s);
      }
    } else if (!r.active && was_active) {
      starting_ = Start::kNone;
      surgeon_.stop(s);
    }
  }
  if (starting_ == Start::kAwaitReset) {
    if (in.pose_resets != resets_seen_) {
      surgeon_.rest_at(s);
      settle_until_ns_ = s.stamp_ns + static_cast<std::int64_t>(p_.settle_s * 1e9);
      starting_ = Start::kSettle;
    } else if (in.reset_failed && !out.reset_wanted) {  // a failure on the request's tick is an older reset's
      start_task(s);  // no reset: from where the tool is
    }
  }
  if (starting_ == Start::kSettle && s.stamp_ns >= settle_until_ns_) start_task(s);

  surgeon_.update(s, out_);

  if (in.prompt != nullptr) {
    const MvcPrompt& m = *in.prompt;
    if (!m.contract) {
      mvc_until_ns_ = 0;  // the recording ended (or a rest one began): relax
    } else if (m.command_id != mvc_command_) {
      mvc_command_ = m.command_id;
      // Contracting at once, through the lead-in, so that the window opens on a held
      // contraction; the bound only matters when the end is never heard.
      const double hold_s = m.lead_in_s + m.window_s + kMvcOverrun_s;
      const double bounded_s = std::isfinite(hold_s) ? std::clamp(hold_s, 0.0, 600.0) : 0.0;
      mvc_until_ns_ = s.stamp_ns + static_cast<std::int64_t>(bounded_s * 1e9);
    }
  }
  if (s.stamp_ns < mvc_until_ns_) {
    out_.drive.setOnes();
    out_.co_contraction = 1.0;
  }
  if (out_.pedal != pedal_out_ || s.stamp_ns >= next_pedal_ns_) {
    pedal_out_ = out_.pedal;
    next_pedal_ns_ = s.stamp_ns + pedal_period_ns_;
    out.pedal_due = true;
  }
  if (ticks_++ == 0 || s.stamp_ns >= next_drive_ns_) {
    next_drive_ns_ = s.stamp_ns + static_cast<std::int64_t>(p_.drive_period_s * 1e9);
    out.drive_due = true;
  }
  if (out_.done && !reported_done_) {
    reported_done_ = true;
    out.completed_task = current_.task;
    out.completed_duration_s = out_.duration_s;
    out.completed_marks = out_.marks_done;
    surgeon_.stop(s);
    current_.active = false;
  }
}

ResetWait::Result ResetWait::poll(std::int64_t now_ns, bool answered, bool ok) {
  if (!waiting_) return Result::kIdle;
  if (answered) {
    waiting_ = false;
    return ok ? Result::kReset : Result::kRefused;
  }
  if (now_ns >= deadline_ns_) {
    waiting_ = false;
    return Result::kTimedOut;
  }
  return Result::kWaiting;
}

bool FaultReset::due(std::int64_t now_ns, bool robot_fault, bool trial_running, bool trial_reset_waiting) {
  if (!robot_fault || trial_running || trial_reset_waiting) return false;
  if (sent_ && now_ns - last_sent_ns_ <= period_ns_) return false;
  sent_ = true;
  last_sent_ns_ = now_ns;
  reported_ = false;
  return true;
}

bool FaultReset::take_report(bool answered) {
  if (reported_ || !answered) return false;
  reported_ = true;
  return true;
}

void StopRetry::begin(std::int64_t now_ns, std::uint32_t trial) {
  active_ = true;
  next_ns_ = now_ns;
  trial_ = trial;
  sends_ = 0;
}

StopRetry::Action StopRetry::poll(std::int64_t now_ns, bool answered, std::uint32_t session_trial) {
  if (!active_) return Action::kIdle;
  if (answered) {
    active_ = false;
    return Action::kAnswered;
  }
  // Only once it was sent: the session may not yet show the trial the stop is for.
  if (sends_ > 0 && trial_ != 0 && session_trial != trial_) {
    active_ = false;
    return Action::kMovedOn;
  }
  if (now_ns < next_ns_) return Action::kWait;
  if (sends_ == kMaxSends) {
    active_ = false;
    return Action::kGaveUp;
  }
  ++sends_;
  next_ns_ = now_ns + retry_ns_;
  return Action::kSend;
}

}  // namespace avf::sim
