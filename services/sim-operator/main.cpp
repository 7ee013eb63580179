// sim-operator: the simulated surgeon (issue 7), a shell around avf::sim::TrialRunner
// (common/sim/include/avf/sim/trial_runner.hpp: trials, reset and settle, MVC override,
// when the pedal and the drive are due).
//
// Threads: the RobotState listener runs the runner and answers RobotState(k) with
// HandWrench(k) (robot-driver waits for it in lockstep), writing the pedal just before it
// when due and the muscle drive. The main thread sends the commands and waits for their
// answers on the wall clock (ResetWait: COMMAND_SIM_RESET_ROBOT to robot-driver;
// StopRetry: COMMAND_TRIAL_STOP "completed" to experiment-logger), keeps the pedal alive
// while no RobotState arrives and shows the status. Requests (the latched SessionState
// or `autostart`) and intent-estimator's calibration prompts (the latched Calibration,
// docs/sim-operator.md: the surgeon contracts for the window the estimator announced, not
// on vfctl's command, which a just-started vfctl may not have delivered here) reach the
// listener through Latest boxes and atomics.
#include <atomic>
#include <cmath>
#include <mutex>

#include "avf/core/latest.hpp"
#include "avf/dds/service.hpp"
#include "avf/sim/trial_runner.hpp"

namespace avf {
namespace {

Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

void run(ServiceContext& ctx, sim::OperatorParams& p) {
  sim::TrialRunner runner;
  runner.configure(p, sim::load_tasks(p.tasks_dir));
  dds::Writer<msg::HandWrench> wrench_writer(ctx.participant());
  dds::Writer<msg::MuscleDrive> drive_writer(ctx.participant());
  dds::Writer<msg::Pedal> pedal_writer(ctx.participant());
  dds::Writer<msg::SessionCommand> command_writer(ctx.participant());
  auto& c_answered = ctx.counter("hand_wrenches_sent");
  auto& c_trials = ctx.counter("trials_completed");
  // Simulated time of the running trial: deploy/run-sim-lab.sh's progress line (rate, ETA).
  auto& c_trial_time = ctx.counter("trial_sim_time_ms");

  Latest<sim::TrialRequest> request_box;
  std::mutex status_mutex;
  std::string status = "idle";
  std::atomic<bool> pedal_pressed{false};
  std::atomic<int> completed_task{0}, completed_marks{0};
  std::atomic<double> completed_duration_s{0.0};
  Latest<sim::MvcPrompt> prompt_box;
  std::atomic<bool> reset_wanted{false}, reset_failed{false};
  std::atomic<bool> robot_fault{false};  // the newest RobotState said FAULT
  // Two threads write the pedal (the listener, the keep-alive): seq taken and written under one
  // lock, or a reader sees the numbers out of order and counts a late sample as lost.
  std::mutex pedal_mutex;
  std::uint64_t pedal_seq = 0;
  std::atomic<std::int64_t> last_pedal_ns{0};  // monotonic, of the last pedal written
  auto write_pedal = [&](msg::Pedal& m, std::int64_t stamp_ns, bool pressed) {
    m.stamp_ns(stamp_ns);
    m.pressed(pressed);
    std::lock_guard lock(pedal_mutex);
    m.seq(pedal_seq++);
    pedal_writer.write(m);
  };
  if (p.autostart > 0) {
    const sim::Subject& s = *p.find_subject(p.autostart_subject);  // checked with the configuration
    request_box.put({true, static_cast<int>(p.autostart), s.seed, s.skill});
  }

  std::uint64_t request_seen = 0, prompt_seen = 0, drive_seq = 0;  // the listener's state from here
  sim::TrialTick tick;
  sim::TrialRequest request;
  sim::MvcPrompt prompt;
  sim::TrialTickOutput due;
  msg::HandWrench wrench;
  msg::MuscleDrive drive;
  msg::Pedal pedal, idle_pedal;  // the listener's, the keep-alive's
  pedal.source("sim-operator");
  idle_pedal.source("sim-operator");
  dds::Reader<msg::RobotState> state_reader(ctx.participant(), [&](const msg::RobotState& s, const auto&) {
    tick.state.stamp_ns = s.stamp_ns();
    tick.state.tip_position = vec(s.tip_position());
    tick.state.tip_velocity = vec(s.tip_velocity());
    tick.state.in_contact = s.in_contact();
    tick.state.contact_force = s.contact_force();
    tick.state.fixture_force = vec(s.applied_f_ve());
    tick.pose_resets = s.pose_resets();
    robot_fault.store(s.mode() == msg::ROBOT_MODE_FAULT, std::memory_order_relaxed);
    tick.request = request_box.try_take(request, request_seen) ? &request : nullptr;
    tick.prompt = prompt_box.try_take(prompt, prompt_seen) ? &prompt : nullptr;
    tick.reset_failed = reset_failed.load() && reset_failed.exchange(false);
    runner.update(tick, due);
    const sim::SurgeonOutput& out = runner.output();
    if (due.reset_wanted) reset_wanted.store(true);
    if (due.pedal_due) {
      pedal_pressed.store(out.pedal);
      write_pedal(pedal, s.stamp_ns(), out.pedal);
      last_pedal_ns.store(monotonic_ns());
    }
    wrench.stamp_ns(s.stamp_ns());
    wrench.seq(s.seq());
    wrench.force({out.force.x(), out.force.y(), out.force.z()});
    wrench.torque({0.0, 0.0, 0.0});
    wrench_writer.write(wrench);
    c_answered.fetch_add(1, std::memory_order_relaxed);
    if (due.drive_due) {
      drive.stamp_ns(s.stamp_ns());
      drive.seq(drive_seq++);
      for (std::size_t c = 0; c < 8; ++c) drive.drive()[c] = out.drive[static_cast<int>(c)];
      drive.co_contraction(out.co_contraction);
      drive_writer.write(drive);
    }
    if (due.completed_task > 0) {
      completed_duration_s.store(due.completed_duration_s);
      completed_marks.store(due.completed_marks);
      completed_task.store(due.completed_task);
    }
    if (runner.ticks() % 100 == 0) {  // the status string for the heartbeat (try-lock: never blocks here)
      c_trial_time.store(std::llround(1e3 * runner.trial_time_s()));
      std::unique_lock lock(status_mutex, std::try_to_lock);
      if (lock.owns_lock()) status = runner.status();
    }
  });

  std::atomic<std::uint32_t> session_trial{0};  // trial_id while a trial is active, else 0
  dds::Reader<msg::SessionState> session_reader(ctx.participant(), [&](const msg::SessionState& s, const auto&) {
    session_trial.store(s.trial_active() ? s.trial_id() : 0u);
    if (p.autostart > 0) return;
    const sim::Subject& subject = p.subject_or_first(s.subject().to_string());
    if (s.trial_active() && subject.id != s.subject().to_string())
      ctx.log().warn("subject '{}' not in sim_operator.subjects: using {}", s.subject().to_string(), subject.id);
    request_box.put({s.trial_active(), static_cast<int>(s.task()), subject.seed, subject.skill});
  });
  // intent-estimator announces each recording on its latched Calibration: a sim-operator
  // that matched it late (started after the command) still gets the prompt at once.
  std::uint64_t contracting_for = 0;  // the listener thread's: what the log last said
  dds::Reader<msg::Calibration> prompt_reader(ctx.participant(), [&](const msg::Calibration& c, const auto&) {
    const sim::MvcPrompt m{c.prompt_command_id(), c.prompt() == msg::PROMPT_MVC, c.prompt_lead_in_s(),
                           c.prompt_window_s()};
    prompt_box.put(m);
    if (m.contract && m.command_id != contracting_for) {
      contracting_for = m.command_id;
      ctx.log().info("EMG calibration prompt (command {}): contracting fully now; the {} s window opens {} s after "
                     "the prompt", m.command_id, m.window_s, m.lead_in_s);
    } else if (!m.contract && contracting_for != 0) {
      contracting_for = 0;
      ctx.log().info("EMG calibration prompt over (command {}): relaxing", m.command_id);
    }
  });
  // robot-driver's to the trial's reset and to a fault's, experiment-logger's to the stop
  sim::ReplySlot reset_reply, fault_reset_reply, stop_reply;
  dds::Reader<msg::CommandReply> reply_reader(ctx.participant(), [&](const msg::CommandReply& r, const auto&) {
    for (sim::ReplySlot* slot : {&reset_reply, &fault_reset_reply, &stop_reply})
      slot->offer(r.command_id(), r.ok(), r.message().to_string());
  });

  sim::ResetWait reset_wait;
  sim::StopRetry stop_retry;
  reset_wait.configure(p.reset_timeout_s);
  stop_retry.configure(p.stop_retry_s);
  std::uint64_t command_id = static_cast<std::uint64_t>(wall_clock_ns());
  auto command = [&](auto kind, const char* target, sim::ReplySlot& reply) {  // its answer expected in `reply`
    msg::SessionCommand c;
    c.command_id(++command_id);
    c.kind(kind);
    c.target(target);
    reply.expect(command_id);
    return c;
  };
  msg::SessionCommand stop_command;
  ctx.ready(p.autostart > 0 ? "autostart task " + std::to_string(p.autostart) : "idle: waiting for a trial");
  std::string shown;
  sim::FaultReset fault_reset;  // a refused reset is asked again every 2 s
  while (!ctx.stop_requested()) {
    ctx.wait_for_stop(std::chrono::milliseconds(5));
    const std::int64_t now = monotonic_ns();
    if (sim::pedal_fill_in_due(now, last_pedal_ns.load(), runner.pedal_period_ns())) {  // no RobotState
      last_pedal_ns.store(now);
      write_pedal(idle_pedal, wall_clock_ns(), pedal_pressed.load());
    }
    // The robot in FAULT between trials (experiment-logger aborted the trial and starts no
    // other): the simulated staff put the robot back at its start pose, as a lab's would
    // put the tool back through the trocar (docs/sim-operator.md, "A FAULT").
    if (fault_reset.due(now, robot_fault.load(), session_trial.load() != 0, reset_wait.waiting())) {
      msg::SessionCommand c = command(msg::COMMAND_SIM_RESET_ROBOT, "robot-driver", fault_reset_reply);
      c.stamp_ns(wall_clock_ns());
      command_writer.write(c);
      ctx.log().warn("robot-driver is in FAULT with no trial running: asking it to reset the robot");
    }
    if (const auto r = fault_reset_reply.reply(); fault_reset.take_report(r.has_value())) {
      (r->ok ? ctx.log().info("robot-driver: {}", r->message) : ctx.log().warn("robot-driver: {}", r->message));
    }
    if (reset_wanted.exchange(false)) {
      msg::SessionCommand c = command(msg::COMMAND_SIM_RESET_ROBOT, "robot-driver", reset_reply);
      c.stamp_ns(wall_clock_ns());
      command_writer.write(c);
      reset_wait.begin(now);
    }
    if (reset_wait.waiting()) {
      const auto reply = reset_reply.reply();
      const auto result = reset_wait.poll(now, reply.has_value(), reply && reply->ok);
      if (result == sim::ResetWait::Result::kRefused || result == sim::ResetWait::Result::kTimedOut) {
        ctx.log().warn("robot-driver did not reset the robot ({}): the trial starts where the tool is",
                       reply ? reply->message : "no answer within " + std::to_string(p.reset_timeout_s) + " s");
        reset_failed.store(true);
      }
    }
    if (const int done = completed_task.exchange(0); done > 0) {
      c_trials.fetch_add(1);
      stop_command = command(msg::COMMAND_TRIAL_STOP, "experiment-logger", stop_reply);
      stop_command.task(static_cast<std::uint32_t>(done));
      stop_command.text("completed");
      stop_retry.begin(now, session_trial.load());
      ctx.log().info("task {} completed in {:.2f} s of simulated time ({} marks): sending the trial stop", done,
                     completed_duration_s.load(), completed_marks.load());
    }
    if (stop_retry.active()) {
      const auto reply = stop_reply.reply();
      switch (stop_retry.poll(now, reply.has_value(), session_trial.load())) {
        case sim::StopRetry::Action::kAnswered: ctx.log().info("experiment-logger: {}", reply->message); break;
        case sim::StopRetry::Action::kGaveUp:
          ctx.log().error("experiment-logger did not answer the trial stop (sent 10 times): stop the trial by hand");
          break;
        case sim::StopRetry::Action::kSend:
          if (stop_retry.sends() > 1)
            ctx.log().warn("no answer to the trial stop yet: sending it again ({})", stop_retry.sends());
          stop_command.stamp_ns(wall_clock_ns());
          command_writer.write(stop_command);
          break;
        default: break;
      }
    }
    std::unique_lock lock(status_mutex);
    const std::string st = status;
    lock.unlock();
    if (st != shown) ctx.set_state(msg::PROCESS_RUNNING, shown = st);
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::sim::OperatorParams>("sim-operator", argc, argv, avf::run);
}
