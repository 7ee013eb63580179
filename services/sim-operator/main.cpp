// sim-operator: the simulated surgeon (issue 7), a thin shell around
// avf::sim::SimulatedSurgeon (common/sim).
//
// Every RobotState(k) is answered in the listener with HandWrench(k) (robot-driver waits
// for it in lockstep). The muscle drive is published every drive_period_s of simulated
// time (RobotState stamps), the pedal on every change and at least every 50 ms of wall
// time (the driver counts a pedal silent for pedal_timeout_s as released). A trial starts
// when the latched SessionState says one is active (or at once with `autostart`), and
// when the task is done the surgeon sends COMMAND_TRIAL_STOP "completed" to
// experiment-logger and goes idle: pedal released, the hand holding the tool.
//
// Repeatable trials (reset_robot): before a trial the robot is put back at its start
// pose (COMMAND_SIM_RESET_ROBOT to robot-driver); at the first RobotState that shows the
// reset (pose_resets changed) the hand takes hold there afresh, and the task starts
// settle_s of simulated time later. With the seeded surgeon, lockstep and the pedal
// written in the listener just before the HandWrench of its tick, a trial does not
// depend on when its command arrived (only the EMG chain's timing remains wall-clock).
#include <map>
#include <mutex>
#include <optional>
#include <sstream>

#include <cmath>

#include "avf/latest.hpp"
#include "avf/service.hpp"
#include "avf/sim/surgeon.hpp"

namespace avf {
namespace {

struct Params {
  std::filesystem::path tasks_dir = "tasks";
  std::int64_t autostart = 0;            // task number; 0: wait for SessionState
  std::string autostart_subject = "S01";
  double drive_period_s = 0.005;
  double pedal_period_s = 0.05;
  bool reset_robot = true;
  double settle_s = 0.5;
  double reset_timeout_s = 3.0;
  double stop_retry_s = 2.0;
  std::string subjects_text = "S01:1:0.5,S02:2:0.3,S03:3:0.7";  // id:seed:skill,...
  sim::SurgeonParams surgeon;
  std::map<std::string, std::pair<std::uint64_t, double>> subjects;

  void declare(config::Section& top) {
    top.section("sim_operator", "sim-operator: the simulated surgeon", [this](config::Section& s) {
      s.path("tasks_dir", tasks_dir, "directory of the task files task1.json .. task3.json");
      s.integer("autostart", autostart, {.min = 0, .max = 3}, "",
                "start this task at once (tests without experiment-logger); 0: wait for SessionState");
      s.string("autostart_subject", autostart_subject, "subject id used by autostart");
      s.number("drive_period_s", drive_period_s, {.min = 0.001, .max = 0.1}, "s",
               "muscle drive published every this much simulated time");
      s.number("pedal_period_s", pedal_period_s, {.min = 0.01, .max = 0.5}, "s",
               "pedal republished at least this often (simulated time; wall time while no robot state arrives)");
      s.boolean("reset_robot", reset_robot,
                "before each trial ask robot-driver to put the robot back at its start pose (simulation), "
                "so that every trial starts from the same state");
      s.number("settle_s", settle_s, {.min = 0.0, .max = 10.0}, "s",
               "simulated time the hand holds the tool at the reset pose before the task starts");
      s.number("reset_timeout_s", reset_timeout_s, {.min = 0.1, .max = 60.0}, "s",
               "wall-clock wait for robot-driver's answer; without one the trial starts where the tool is");
      s.number("stop_retry_s", stop_retry_s, {.min = 0.1, .max = 60.0}, "s",
               "a trial stop without experiment-logger's answer is sent again after this long (10 times at most)");
      s.string("subjects", subjects_text, "subject table id:seed:skill, comma separated (skill in [0, 1])");
      s.section("surgeon", "the model (common/sim/include/avf/sim/surgeon.hpp)",
                [this](config::Section& m) { surgeon.declare(m); });
      subjects.clear();
      std::string why;
      std::stringstream ss(subjects_text);
      std::string item;
      while (std::getline(ss, item, ',')) {
        const auto a = item.find(':'), b = item.rfind(':');
        try {
          if (a == std::string::npos || a == b) throw std::invalid_argument("");
          const auto seed = std::stoull(item.substr(a + 1, b - a - 1));
          const double skill = std::stod(item.substr(b + 1));
          if (!(skill >= 0 && skill <= 1)) throw std::invalid_argument("");
          subjects[item.substr(0, a)] = {seed, skill};
        } catch (const std::exception&) {
          why = "entry '" + item + "' is not id:seed:skill with skill in [0, 1]";
        }
      }
      s.require(why.empty(), "subjects", why);
      s.require(!subjects.empty(), "subjects", "needs at least one subject");
      s.require(autostart == 0 || subjects.count(autostart_subject) > 0, "autostart_subject",
                "'" + autostart_subject + "' is not in subjects");
      for (int k = 1; k <= 3; ++k) {
        const auto f = tasks_dir / ("task" + std::to_string(k) + ".json");
        s.require(std::filesystem::exists(f), "tasks_dir", "no " + f.string());
      }
    });
  }
};

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// A trial request handed from the session listener to the control side.
struct TrialRequest {
  bool active = false;
  int task = 0;
  std::uint64_t seed = 1;
  double skill = 0.5;
};

void run(ServiceContext& ctx, Params& p) {
  // Every task loaded up front: the listener only switches between them.
  std::array<path::TaskDefinition, 4> tasks;
  for (int k = 1; k <= 3; ++k) {
    try {
      tasks[static_cast<std::size_t>(k)] = path::load_task(p.tasks_dir / ("task" + std::to_string(k) + ".json"));
    } catch (const path::PathError& e) {
      throw config::ConfigError("sim_operator", {{"sim_operator.tasks_dir", e.what()}});
    }
  }
  dds::Writer<msg::HandWrench> wrench_writer(ctx.participant());
  dds::Writer<msg::MuscleDrive> drive_writer(ctx.participant());
  dds::Writer<msg::Pedal> pedal_writer(ctx.participant());
  dds::Writer<msg::SessionCommand> command_writer(ctx.participant());
  auto& c_answered = ctx.counter("hand_wrenches_sent");
  auto& c_trials = ctx.counter("trials_completed");

  sim::SimulatedSurgeon surgeon;
  sim::SurgeonParams sp = p.surgeon;
  surgeon.configure(sp);

  Latest<TrialRequest> request_box;
  std::mutex status_mutex;
  std::string status = "idle";
  std::atomic<bool> pedal_pressed{false};
  std::atomic<int> completed_task{0};
  std::atomic<double> completed_duration_s{0.0};
  std::atomic<int> completed_marks{0};

  // Listener state.
  TrialRequest current;
  std::uint64_t request_seen = 0;
  sim::SurgeonInput in;
  sim::SurgeonOutput out;
  msg::HandWrench wrench;
  msg::MuscleDrive drive;
  std::int64_t next_drive_ns = 0;
  std::uint64_t drive_seq = 0;
  bool reported_done = false;
  std::uint64_t states = 0;
  // EMG calibration: during `vfctl emg calibrate mvc` the simulated forearm contracts
  // fully (drive 1 = its MVC) for the recording plus the estimator's settle time, in
  // simulated time; during `rest` it keeps its resting drive.
  std::atomic<double> mvc_request_s{0.0};
  std::int64_t mvc_until_ns = 0;
  // Trial start with a reset of the simulated robot (reset_robot).
  enum class Start { kNone, kAwaitReset, kSettle };
  Start starting = Start::kNone;
  std::uint32_t resets_seen = 0;
  std::int64_t settle_until_ns = 0;
  std::atomic<bool> reset_wanted{false};
  std::atomic<bool> reset_failed{false};
  // Pedal: written in the listener (before the tick's HandWrench, so robot-driver has it
  // for the same tick); the main loop only fills in while no RobotState arrives.
  msg::Pedal pedal;
  pedal.source("sim-operator");
  // Two threads write the pedal (the RobotState listener, the keep-alive below): its seq
  // is taken and written under one lock, or a reader sees the numbers out of order and
  // counts a sample as lost that only came late.
  std::mutex pedal_mutex;
  std::uint64_t pedal_seq = 0;
  std::atomic<std::int64_t> last_pedal_ns{0};  // monotonic, of the last pedal written
  bool pedal_out = false;
  std::int64_t next_pedal_sim_ns = 0;
  const auto pedal_period_ns = static_cast<std::int64_t>(p.pedal_period_s * 1e9);
  if (p.autostart > 0) {
    const auto& s = p.subjects.at(p.autostart_subject);
    request_box.put({true, static_cast<int>(p.autostart), s.first, s.second});
  }

  dds::Reader<msg::RobotState> state_reader(ctx.participant(), [&](const msg::RobotState& s, const auto&) {
    in.stamp_ns = s.stamp_ns();
    in.tip_position = Eigen::Vector3d(s.tip_position()[0], s.tip_position()[1], s.tip_position()[2]);
    in.tip_velocity = Eigen::Vector3d(s.tip_velocity()[0], s.tip_velocity()[1], s.tip_velocity()[2]);
    in.in_contact = s.in_contact();
    in.contact_force = s.contact_force();
    in.fixture_force = Eigen::Vector3d(s.applied_f_ve()[0], s.applied_f_ve()[1], s.applied_f_ve()[2]);
    TrialRequest r;
    auto start_task = [&] {
      sp.seed = current.seed;
      sp.skill = current.skill;
      surgeon.configure(sp);  // validated at start-up; only seed and skill change
      surgeon.start(tasks[static_cast<std::size_t>(current.task)], in);
      reported_done = false;
      starting = Start::kNone;
    };
    if (request_box.try_take(r, request_seen)) {
      const bool was_active = current.active;
      current = r;
      if (r.active && !was_active && r.task >= 1 && r.task <= 3) {
        if (p.reset_robot) {
          starting = Start::kAwaitReset;
          resets_seen = s.pose_resets();
          reset_failed.store(false);
          reset_wanted.store(true);
        } else {
          start_task();
        }
      } else if (!r.active && was_active) {
        starting = Start::kNone;
        surgeon.stop(in);
      }
    }
    if (starting == Start::kAwaitReset) {
      if (s.pose_resets() != resets_seen) {
        surgeon.rest_at(in);
        settle_until_ns = s.stamp_ns() + static_cast<std::int64_t>(p.settle_s * 1e9);
        starting = Start::kSettle;
      } else if (reset_failed.load()) {
        start_task();  // no reset: from where the tool is
      }
    }
    if (starting == Start::kSettle && s.stamp_ns() >= settle_until_ns) start_task();
    surgeon.update(in, out);
    if (const double mvc = mvc_request_s.exchange(0.0); mvc > 0)
      mvc_until_ns = s.stamp_ns() + static_cast<std::int64_t>((mvc + 1.5) * 1e9);
    if (s.stamp_ns() < mvc_until_ns) {
      out.drive.setOnes();
      out.co_contraction = 1.0;
    }
    if (out.pedal != pedal_out || s.stamp_ns() >= next_pedal_sim_ns) {
      pedal_out = out.pedal;
      next_pedal_sim_ns = s.stamp_ns() + pedal_period_ns;
      pedal.stamp_ns(s.stamp_ns());
      pedal.pressed(out.pedal);
      pedal_pressed.store(out.pedal);
      {
        std::lock_guard lock(pedal_mutex);
        pedal.seq(pedal_seq++);
        pedal_writer.write(pedal);
      }
      last_pedal_ns.store(monotonic_ns());
    }
    wrench.stamp_ns(s.stamp_ns());
    wrench.seq(s.seq());
    wrench.force(arr(out.force));
    wrench.torque({0.0, 0.0, 0.0});
    wrench_writer.write(wrench);
    c_answered.fetch_add(1, std::memory_order_relaxed);

    if (states++ == 0 || s.stamp_ns() >= next_drive_ns) {
      next_drive_ns = s.stamp_ns() + static_cast<std::int64_t>(p.drive_period_s * 1e9);
      drive.stamp_ns(s.stamp_ns());
      drive.seq(drive_seq++);
      for (std::size_t c = 0; c < 8; ++c) drive.drive()[c] = out.drive[static_cast<int>(c)];
      drive.co_contraction(out.co_contraction);
      drive_writer.write(drive);
    }
    if (out.done && !reported_done) {
      reported_done = true;
      completed_duration_s.store(out.duration_s);
      completed_marks.store(out.marks_done);
      completed_task.store(current.task);
      surgeon.stop(in);
      current.active = false;
    }
    if (states % 100 == 0) {  // the status string for the heartbeat (try-lock: never blocks here)
      std::unique_lock lock(status_mutex, std::try_to_lock);
      if (lock.owns_lock()) status = surgeon.status();
    }
  });

  std::atomic<std::uint32_t> session_trial{0};  // trial_id while a trial is active, else 0
  dds::Reader<msg::SessionState> session_reader(ctx.participant(), [&](const msg::SessionState& s, const auto&) {
    session_trial.store(s.trial_active() ? s.trial_id() : 0u);
    if (p.autostart > 0) return;
    TrialRequest r;
    r.active = s.trial_active();
    r.task = static_cast<int>(s.task());
    const auto it = p.subjects.find(s.subject().to_string());
    if (it != p.subjects.end()) {
      r.seed = it->second.first;
      r.skill = it->second.second;
    } else if (r.active) {
      ctx.log().warn("subject '{}' not in sim_operator.subjects: using {}", s.subject().to_string(),
                     p.subjects.begin()->first);
      r.seed = p.subjects.begin()->second.first;
      r.skill = p.subjects.begin()->second.second;
    }
    request_box.put(r);
  });

  dds::Reader<msg::SessionCommand> calibration_reader(
      ctx.participant(), [&](const msg::SessionCommand& c, const auto&) {
        if (c.kind() == msg::COMMAND_EMG_CALIBRATE_MVC && std::isfinite(c.value()) && c.value() > 0 &&
            c.value() <= 120) {
          mvc_request_s.store(c.value());
          ctx.log().info("EMG calibration: contracting fully for {} s (+1.5 s settle) of simulated time", c.value());
        }
      });
  // Answers of robot-driver to COMMAND_SIM_RESET_ROBOT.
  // ... and of experiment-logger to COMMAND_TRIAL_STOP.
  // A command whose CommandReply is awaited, matched by its command_id.
  struct Awaited {
    std::uint64_t id = 0;
    std::optional<std::pair<bool, std::string>> reply;  // ok, message
  };
  std::mutex reply_mutex;
  Awaited reset_wait, stop_wait;
  dds::Reader<msg::CommandReply> reply_reader(ctx.participant(), [&](const msg::CommandReply& r, const auto&) {
    std::lock_guard lock(reply_mutex);
    for (Awaited* a : {&reset_wait, &stop_wait})
      if (a->id != 0 && r.command_id() == a->id) a->reply = std::make_pair(r.ok(), r.message().to_string());
  });
  auto await_reply = [&](Awaited& a, std::uint64_t id) {
    std::lock_guard lock(reply_mutex);
    a.id = id;
    a.reply.reset();
  };
  auto reply_of = [&](const Awaited& a) {
    std::lock_guard lock(reply_mutex);
    return a.reply;
  };
  // A trial stop is sent again (every stop_retry_s, up to 10 times) until
  // experiment-logger answers: a logger that has just been restarted may not hear the
  // first one.
  msg::SessionCommand stop_command;
  int stop_tries = 0;
  std::int64_t stop_next_ns = 0;
  std::uint32_t stop_trial = 0;  // the trial the stop is for (0: not known, e.g. autostart)
  msg::Pedal idle_pedal;
  idle_pedal.source("sim-operator");
  std::uint64_t command_id = static_cast<std::uint64_t>(wall_clock_ns());
  ctx.ready(p.autostart > 0 ? "autostart task " + std::to_string(p.autostart) : "idle: waiting for a trial");
  std::string shown;
  std::int64_t reset_deadline_ns = 0;
  while (!ctx.stop_requested()) {
    ctx.wait_for_stop(std::chrono::milliseconds(5));
    const std::int64_t now = monotonic_ns();
    if (now - last_pedal_ns.load() >= pedal_period_ns) {  // no RobotState: keep the pedal alive
      last_pedal_ns.store(now);
      idle_pedal.stamp_ns(wall_clock_ns());
      idle_pedal.pressed(pedal_pressed.load());
      std::lock_guard lock(pedal_mutex);
      idle_pedal.seq(pedal_seq++);
      pedal_writer.write(idle_pedal);
    }
    if (reset_wanted.exchange(false)) {
      msg::SessionCommand c;
      c.stamp_ns(wall_clock_ns());
      c.command_id(++command_id);
      c.kind(msg::COMMAND_SIM_RESET_ROBOT);
      c.target("robot-driver");
      await_reply(reset_wait, command_id);
      command_writer.write(c);
      reset_deadline_ns = now + static_cast<std::int64_t>(p.reset_timeout_s * 1e9);
    }
    if (reset_deadline_ns != 0) {
      const auto reply = reply_of(reset_wait);
      if (reply || now >= reset_deadline_ns) {
        reset_deadline_ns = 0;
        if (!reply || !reply->first) {
          ctx.log().warn("robot-driver did not reset the robot ({}): the trial starts where the tool is",
                         reply ? reply->second : "no answer within " + std::to_string(p.reset_timeout_s) + " s");
          reset_failed.store(true);
        }
      }
    }
    if (const int done = completed_task.exchange(0); done > 0) {
      c_trials.fetch_add(1);
      stop_command.command_id(++command_id);
      stop_command.kind(msg::COMMAND_TRIAL_STOP);
      stop_command.target("experiment-logger");
      stop_command.task(static_cast<std::uint32_t>(done));
      stop_command.text("completed");
      await_reply(stop_wait, command_id);
      stop_tries = 0;
      stop_next_ns = now;
      stop_trial = session_trial.load();
      ctx.log().info("task {} completed in {:.2f} s of simulated time ({} marks): sending the trial stop", done,
                     completed_duration_s.load(), completed_marks.load());
    }
    if (stop_next_ns != 0) {
      const auto reply = reply_of(stop_wait);
      const bool moved_on = stop_tries > 0 && stop_trial != 0 && session_trial.load() != stop_trial;
      if (reply || moved_on) {  // answered, or the trial is over (or another began): never stop that one
        stop_next_ns = 0;
        if (reply) ctx.log().info("experiment-logger: {}", reply->second);
      } else if (now >= stop_next_ns) {
        if (stop_tries++ == 10) {
          stop_next_ns = 0;
          ctx.log().error("experiment-logger did not answer the trial stop (sent 10 times): stop the trial by hand");
        } else {
          if (stop_tries > 1) ctx.log().warn("no answer to the trial stop yet: sending it again ({})", stop_tries);
          stop_command.stamp_ns(wall_clock_ns());
          command_writer.write(stop_command);
          stop_next_ns = now + static_cast<std::int64_t>(p.stop_retry_s * 1e9);
        }
      }
    }
    std::string st;
    {
      std::lock_guard lock(status_mutex);
      st = status;
    }
    if (st != shown) {
      shown = st;
      ctx.set_state(msg::PROCESS_RUNNING, st);
    }
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("sim-operator", argc, argv, avf::run);
}
