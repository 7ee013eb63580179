// robot-driver: owns the control clock and the robot backend. Each tick k:
//   sense(k) -> publish RobotState(k) -> wait for FixtureCommand(k) (and, in simulation,
//   HandWrench(k)) -> act(): watchdog, safety stage, hierarchical controller, torque out.
// The tick itself is avf::robot::Driver (common/robot, no DDS); this file is the shell:
// the clock (real time on absolute deadlines, or lockstep), the topics, the backend.
// ARCHITECTURE.md (Timing), docs/robot.md (section "robot-driver").
//
// COMMAND_SIM_RESET_ROBOT (simulation, while idle) puts the robot back at its start pose
// between two ticks; RobotState.pose_resets counts it, and a reply thread answers the
// command, so the control thread neither formats nor waits for anything.
#include <atomic>
#include <cmath>
#include <memory>
#include <thread>

#include "avf/dds/types.hpp"
#include "avf/mailbox.hpp"
#include "avf/robot/driver.hpp"
#include "avf/robot/sim_plant.hpp"
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  std::string backend = "sim";
  std::string clock = "realtime";
  double command_wait_fraction = 0.5;
  double lockstep_timeout_s = 0.1;
  double wait_for_peers_s = 0.0;
  std::int64_t stop_after_ticks = 0;
  std::string enable_source = "pedal";
  double pedal_timeout_s = 1.0;
  bool wait_hand_wrench = true;
  std::int64_t hand_wrench_timeout_ticks = 100;
  double max_hand_force = 200.0;
  robot::DriverParams driver;
  robot::SimParams sim;
  bool lock_memory = false;
  std::int64_t fifo_priority = 0;
  std::int64_t cpu = -1;

  void declare(avf::config::Section& top) {
    top.section("robot_driver", "robot-driver", [this](avf::config::Section& s) {
      s.string("backend", backend, "the robot behind the driver (a lab adds its own: docs/robot.md)", {"sim"});
      s.string("clock", clock,
               "realtime: ticks on absolute deadlines; lockstep: the next tick starts as soon as this "
               "tick's command arrived (simulation only)",
               {"realtime", "lockstep"});
      s.number("command_wait_fraction", command_wait_fraction, {.min = 0.0, .max = 0.95}, "",
               "realtime: part of the period to wait for the fixture command of the current tick");
      s.number("lockstep_timeout_s", lockstep_timeout_s, {.min = 1e-4, .max = 10.0}, "s",
               "lockstep: wall-clock wait for this tick's command before the tick counts it missed");
      s.number("wait_for_peers_s", wait_for_peers_s, {.min = 0.0, .max = 600.0}, "s",
               "before the first tick, wait up to this long for a fixture-command publisher and a "
               "robot-state subscriber and handshake tick 0 with them (scripted and lockstep runs start "
               "with their peers; the backend is not stepped meanwhile, so keep 0 on a real robot)");
      s.integer("stop_after_ticks", stop_after_ticks, {.min = 0}, "ticks",
                "stop (exit 0) after this many ticks, logging the final counters (scripted runs; 0: never)");
      s.string("enable_source", enable_source,
               "pedal: fixture force only while the Pedal topic says pressed; always: enable held "
               "(simulation and tests without a pedal)",
               {"pedal", "always"});
      s.number("pedal_timeout_s", pedal_timeout_s, {.min = 0.01, .max = 60.0}, "s",
               "a pedal that has not published for this long counts as released (wall clock)");
      s.section("hand_wrench", "simulation: the simulated operator's hand on the tool",
                [this](avf::config::Section& h) {
                  h.boolean("wait", wait_hand_wrench,
                            "while a hand-wrench publisher is matched, wait for the HandWrench of the "
                            "current tick as for the command");
                  h.integer("timeout_ticks", hand_wrench_timeout_ticks, {.min = 1, .max = 100000}, "ticks",
                            "a hand wrench older than this many ticks is dropped (zero wrench)");
                  h.number("max_force", max_hand_force, {.min = 0.0, .max = 2000.0, .min_exclusive = true},
                           "N", "a hand wrench with a larger or non-finite force is rejected");
                });
      driver.declare(s);
      s.section("sim", "simulation backend", [this](avf::config::Section& m) { sim.declare(m, false); });
      s.section("realtime", "real-time set-up", [this](avf::config::Section& r) {
        r.boolean("lock_memory", lock_memory, "mlockall at start");
        r.integer("fifo_priority", fifo_priority, {.min = 0, .max = 99}, "",
                  "SCHED_FIFO priority of the control thread (0: normal scheduling)");
        r.integer("cpu", cpu, {.min = -1, .max = 1023}, "", "pin the control thread to a CPU (-1: no)");
      });
      s.require(clock != "lockstep" || backend == "sim", "clock", "lockstep needs the sim backend");
    });
  }
};

msg::RobotMode to_msg(robot::DriverMode m) {
  switch (m) {
    case robot::DriverMode::kIdle: return msg::ROBOT_MODE_IDLE;
    case robot::DriverMode::kActive: return msg::ROBOT_MODE_ACTIVE;
    case robot::DriverMode::kSafe: return msg::ROBOT_MODE_SAFE;
    case robot::DriverMode::kFault: return msg::ROBOT_MODE_FAULT;
  }
  return msg::ROBOT_MODE_FAULT;
}

template <class Array, class Vec>
void copy_to(Array& a, const Vec& v) {
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = v(static_cast<Eigen::Index>(i));
}

void fill_state(const robot::DriverSnapshot& s, msg::RobotState& m) {
  m.stamp_ns(s.stamp_ns);
  m.seq(s.seq);
  m.mode(to_msg(s.mode));
  m.enabled(s.enabled);
  copy_to(m.q(), s.q);
  copy_to(m.dq(), s.qd);
  copy_to(m.tau_measured(), s.tau_measured);
  copy_to(m.tau_commanded(), s.tau_commanded);
  copy_to(m.tip_position(), s.tip);
  copy_to(m.tip_velocity(), s.tip_velocity);
  copy_to(m.tool_axis(), s.tool_axis);
  copy_to(m.f_h(), s.f_h);
  copy_to(m.trocar_error(), s.trocar_error);
  m.trocar_rotation_error(s.trocar_rotation_error);
  m.in_contact(s.in_contact);
  m.contact_force(s.contact_force);
  copy_to(m.applied_f_ve(), s.applied_f_ve);
}

// What the listeners hand to the control thread (trivially copyable).
struct CommandSlot {
  std::uint64_t seq;
  double f[3];
  bool engaged;
};
struct WrenchSlot {
  std::uint64_t seq;
  double f[3];
  double m[3];
};
struct PedalSlot {
  bool pressed;
  std::int64_t received_ns;  // monotonic
  std::int64_t stamp_ns;     // the sender's
};

void run(avf::ServiceContext& ctx, Params& p) {
  // The backend.
  robot::SimPlant plant;
  std::unique_ptr<robot::Backend> backend;
  p.sim.period_s = p.driver.period_s;
  try {
    plant.configure(p.driver.model, p.sim);
    plant.reset();
    backend = std::make_unique<robot::SimBackend>(plant);
  } catch (const config::ConfigError& e) {
    throw config::ConfigError("robot_driver.sim", e.issues());
  }
  robot::Driver driver;
  driver.configure(p.driver, *backend);
  const std::string why = driver.start();
  if (!why.empty()) throw std::runtime_error("robot-driver cannot start: " + why);
  const bool lockstep = p.clock == "lockstep";
  const bool use_pedal = p.enable_source == "pedal";
  ctx.log().info("backend {}, clock {}, period {} ms, enable {}, trocar ({:.3f}, {:.3f}, {:.3f}) m", p.backend,
                 p.clock, 1e3 * p.driver.period_s, p.enable_source, driver.trocar_point().x(),
                 driver.trocar_point().y(), driver.trocar_point().z());

  auto& c_late = ctx.counter("late_commands");
  auto& c_missed = ctx.counter("missed_commands");
  auto& c_rejected = ctx.counter("rejected_commands");
  auto& c_safe = ctx.counter("safe_mode_entries");
  auto& c_fault = ctx.counter("fault_entries");
  auto& c_wrench_rejected = ctx.counter("rejected_hand_wrenches");
  auto& c_wrench_missed = ctx.counter("missed_hand_wrenches");
  auto& c_backend = ctx.counter("backend_failures");
  auto& c_saturated = ctx.counter("force_saturated_ticks");

  // The tick whose state was published last: a command or wrench for an earlier tick
  // arrived after its tick had gone on (late).
  std::atomic<std::uint64_t> current_tick{0};
  auto& c_wrench_late = ctx.counter("late_hand_wrenches");
  Mailbox<CommandSlot> commands;
  Mailbox<WrenchSlot> wrenches;
  Mailbox<PedalSlot> pedal;
  dds::Writer<msg::RobotState> state_writer(ctx.participant());
  dds::Reader<msg::FixtureCommand> cmd_reader(ctx.participant(), [&](const msg::FixtureCommand& c, const auto&) {
    if (c.seq() < current_tick.load(std::memory_order_acquire)) c_late.fetch_add(1);
    commands.put({c.seq(), {c.f_ve()[0], c.f_ve()[1], c.f_ve()[2]}, c.engaged()});
  });
  dds::Reader<msg::HandWrench> wrench_reader(ctx.participant(), [&](const msg::HandWrench& w, const auto&) {
    if (w.seq() < current_tick.load(std::memory_order_acquire)) c_wrench_late.fetch_add(1);
    WrenchSlot s{w.seq(), {w.force()[0], w.force()[1], w.force()[2]}, {w.torque()[0], w.torque()[1], w.torque()[2]}};
    const Eigen::Vector3d f(s.f), m(s.m);
    if (!f.allFinite() || !m.allFinite() || f.norm() > p.max_hand_force) {
      c_wrench_rejected.fetch_add(1);
      return;
    }
    wrenches.put(s);
  });
  dds::Reader<msg::Pedal> pedal_reader(ctx.participant(), [&](const msg::Pedal& m, const auto&) {
    pedal.put({m.pressed(), monotonic_ns(), m.stamp_ns()});
  });

  const auto rt = apply_realtime({.lock_memory = p.lock_memory,
                                  .fifo_priority = static_cast<int>(p.fifo_priority),
                                  .cpu = static_cast<int>(p.cpu)});
  for (const auto& a : rt.applied) ctx.log().info("real-time: {}", a);
  for (const auto& f : rt.failed) ctx.log().warn("real-time: {}", f);

  // COMMAND_SIM_RESET_ROBOT: the listener hands the command id to the control thread,
  // which performs it between two ticks and hands back the outcome; the reply thread
  // answers.
  std::atomic<std::uint64_t> reset_request{0};
  std::atomic<std::uint64_t> reset_done_id{0};
  std::atomic<int> reset_outcome{0};  // index into reset_texts
  const std::string reset_texts[] = {"robot at its start pose",
                                     "refused: the driver is not idle (the pedal is pressed, or it is in SAFE or FAULT)",
                                     "refused: the backend is not the simulation", "refused: the restart failed"};
  std::uint32_t pose_resets = 0;
  dds::Writer<msg::CommandReply> reply_writer(ctx.participant());
  dds::Reader<msg::SessionCommand> command_reader(ctx.participant(), [&](const msg::SessionCommand& c, const auto&) {
    if (c.kind() == msg::COMMAND_SIM_RESET_ROBOT && (c.target().size() == 0 || c.target() == "robot-driver"))
      reset_request.store(c.command_id() == 0 ? 1 : c.command_id());
  });
  // Declared after the writer: stopped and joined before it goes (also when the loop
  // ends through stop_after_ticks, without a stop request).
  std::jthread reply_thread([&](std::stop_token stop) {
    while (!stop.stop_requested() && ctx.wait_for_stop(std::chrono::milliseconds(5))) {
      const std::uint64_t id = reset_done_id.exchange(0);
      if (id == 0) continue;
      const int o = reset_outcome.load();
      msg::CommandReply r;
      r.stamp_ns(wall_clock_ns());
      r.command_id(id);
      r.responder("robot-driver");
      r.ok(o == 0);
      r.message(reset_texts[o]);
      reply_writer.write(r);
      ctx.log().info("sim reset: {}", reset_texts[o]);
    }
  });

  msg::RobotState state;
  const auto period_ns = static_cast<std::int64_t>(std::llround(p.driver.period_s * 1e9));
  const auto wait_ns = static_cast<std::int64_t>(p.command_wait_fraction * static_cast<double>(period_ns));
  const auto lockstep_wait_ns = static_cast<std::int64_t>(p.lockstep_timeout_s * 1e9);
  const auto pedal_timeout_ns = static_cast<std::int64_t>(p.pedal_timeout_s * 1e9);
  PeriodicLoop loop(period_ns);
  ctx.attach_loop(&loop);
  ctx.ready(std::string(lockstep ? "lockstep" : "real-time") + " " + p.backend + ": publishing robot state");
  bool answered = false, sensed_first = false;
  {
    const std::int64_t give_up = monotonic_ns() + static_cast<std::int64_t>(p.wait_for_peers_s * 1e9);
    while ((cmd_reader.matched_writers() == 0 || state_writer.matched_readers() == 0) &&
           monotonic_ns() < give_up && ctx.wait_for_stop(std::chrono::milliseconds(10))) {
    }
    // Handshake on tick 0: discovery is not symmetric, so the first states can reach a
    // peer that has not matched yet. Repeat state 0 until its command (and, with a
    // hand-wrench publisher, its wrench) is back; the run then starts with its peers.
    if (cmd_reader.matched_writers() > 0) {
      driver.sense(0);
      sensed_first = true;
      fill_state(driver.snapshot(), state);
      state.missed_inputs(0);
      CommandSlot c{};
      WrenchSlot w{};
      while (!answered && monotonic_ns() < give_up && !ctx.stop_requested()) {
        state_writer.write(state);
        const std::int64_t until = monotonic_ns() + 10'000'000;
        while (monotonic_ns() < until && !answered) {
          const std::uint32_t ce = commands.events();
          const bool wrench_ok = !p.wait_hand_wrench || wrench_reader.matched_writers() == 0 ||
                                 (wrenches.read(w) && w.seq == 0);
          answered = commands.read(c) && c.seq == 0 && wrench_ok;
          if (!answered) commands.wait_change(ce, until);
        }
      }
    }
    if (!answered)
      ctx.log().warn("no fixture command answered the first state within {} s: starting without one",
                     p.wait_for_peers_s);
  }
  loop.start();

  std::uint64_t wrench_seq = 0;    // seq of the wrench applied now
  bool wrench_applied = false;
  robot::DriverMode last_mode = robot::DriverMode::kIdle;
  std::uint32_t missed_inputs = 0;  // of the previous tick, published with the next state
  bool pedal_pressed = false;       // the pedal in use
  std::int64_t pedal_alive_ns = 0;  // monotonic arrival of the newest pedal sample
  // Heartbeat state and text per DriverMode (kIdle, kActive, kSafe, kFault), built here.
  const msg::ProcessState mode_state[] = {msg::PROCESS_RUNNING, msg::PROCESS_RUNNING, msg::PROCESS_DEGRADED,
                                          msg::PROCESS_DEGRADED};
  const std::string mode_status[] = {"idle", "active", "safe: no fresh fixture commands", "fault"};

  const auto stop_after = static_cast<std::uint64_t>(p.stop_after_ticks);
  std::uint64_t seq = 0;
  for (; !ctx.stop_requested() && (stop_after == 0 || seq < stop_after); ++seq) {
    const std::int64_t tick_start = lockstep ? loop.mark_tick() : loop.wait_next();
    ctx.alive();
    if (seq > 0 || !sensed_first) driver.sense(seq);
    fill_state(driver.snapshot(), state);
    state.missed_inputs(missed_inputs);
    state.pose_resets(pose_resets);
    current_tick.store(seq, std::memory_order_release);
    if (seq > 0 || !answered) state_writer.write(state);  // state 0 was answered in the handshake

    // Wait for this tick's command (and hand wrench), without taking any lock.
    const std::int64_t wait_until = tick_start + (lockstep ? lockstep_wait_ns : wait_ns);
    CommandSlot cmd{};
    WrenchSlot wrench{};
    bool have_cmd = false, have_wrench = false;
    const bool wrench_expected = p.wait_hand_wrench && wrench_reader.matched_writers() > 0;
    for (;;) {
      const std::uint32_t ce = commands.events(), we = wrenches.events();
      if (!have_cmd && commands.read(cmd) && cmd.seq == seq) have_cmd = true;
      if (!have_wrench && wrenches.read(wrench) && wrench.seq == seq) have_wrench = true;
      const bool need_wrench = wrench_expected && !have_wrench;
      if (have_cmd && !need_wrench) break;
      if (monotonic_ns() >= wait_until) break;
      if (!have_cmd) {
        commands.wait_change(ce, wait_until);
      } else {
        wrenches.wait_change(we, wait_until);
      }
    }

    // The hand (simulation): this tick's wrench, else the last one held (a late one is
    // never applied, as for commands) until it is too old.
    if (have_wrench) {
      plant.set_hand_wrench(Eigen::Vector3d(wrench.f), Eigen::Vector3d(wrench.m));
      wrench_seq = wrench.seq;
      wrench_applied = true;
    } else {
      if (wrench_expected) c_wrench_missed.fetch_add(1);
      if (wrench_applied && seq - wrench_seq > static_cast<std::uint64_t>(p.hand_wrench_timeout_ticks)) {
        plant.set_hand_wrench(Eigen::Vector3d::Zero());
        wrench_applied = false;
      }
    }
    missed_inputs = (have_cmd ? 0u : msg::ROBOT_MISSED_COMMAND) |
                    (wrench_expected && !have_wrench ? msg::ROBOT_MISSED_HAND_WRENCH : 0u);

    bool enable = true;
    if (use_pedal) {
      // Lockstep: a pedal stamped with this very tick's time was written in answer to this
      // tick's state (sim-operator) and counts from the next tick, whether it arrived
      // before or after this tick's other inputs: the run does not depend on which.
      PedalSlot ps{};
      if (pedal.read(ps)) {
        pedal_alive_ns = ps.received_ns;
        if (!(lockstep && ps.stamp_ns == driver.snapshot().stamp_ns)) {
          pedal_pressed = ps.pressed;
        }
      }
      enable = pedal_pressed && pedal_alive_ns != 0 && monotonic_ns() - pedal_alive_ns <= pedal_timeout_ns;
    }
    robot::FixtureInput in;
    if (have_cmd) {
      in = {.received = true, .seq = cmd.seq, .f_ve = Eigen::Vector3d(cmd.f), .engaged = cmd.engaged};
    }
    driver.act(in, enable);

    // Between this tick and the next: a requested reset of the simulated robot.
    if (const std::uint64_t id = reset_request.exchange(0); id != 0) {
      int outcome = 0;
      if (p.backend != "sim") {
        outcome = 2;
      } else if (driver.mode() != robot::DriverMode::kIdle) {
        outcome = 1;  // checked before the plant moves: restart() would refuse after it
      } else {
        plant.reposition();
        outcome = driver.restart().empty() ? 0 : 3;
        if (outcome == 0) ++pose_resets;
      }
      reset_outcome.store(outcome);
      reset_done_id.store(id);
    }

    const robot::DriverCounters& dc = driver.counters();
    c_missed.store(static_cast<std::int64_t>(dc.missed_commands), std::memory_order_relaxed);
    c_rejected.store(static_cast<std::int64_t>(dc.rejected_commands), std::memory_order_relaxed);
    c_safe.store(static_cast<std::int64_t>(dc.safe_mode_entries), std::memory_order_relaxed);
    c_fault.store(static_cast<std::int64_t>(dc.fault_entries), std::memory_order_relaxed);
    c_backend.store(static_cast<std::int64_t>(dc.backend_read_failures + dc.backend_write_failures),
                    std::memory_order_relaxed);
    c_saturated.store(static_cast<std::int64_t>(dc.force_saturated), std::memory_order_relaxed);
    if (driver.mode() != last_mode) {
      // On a mode change only: set_state copies a prebuilt text for the heartbeat
      // thread under its short lock; nothing is formatted on the tick.
      last_mode = driver.mode();
      const auto m = static_cast<std::size_t>(last_mode);
      ctx.set_state(mode_state[m], mode_status[m]);
    }
  }
  const robot::DriverCounters& dc = driver.counters();
  ctx.log().info(
      "stopped after {} ticks: missed_commands {} late_commands {} rejected_commands {} "
      "missed_hand_wrenches {} late_hand_wrenches {} rejected_hand_wrenches {} safe_mode_entries {} "
      "fault_entries {}",
      seq, dc.missed_commands, c_late.load(), dc.rejected_commands, c_wrench_missed.load(), c_wrench_late.load(),
      c_wrench_rejected.load(), dc.safe_mode_entries, dc.fault_entries);
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("robot-driver", argc, argv, avf::run);
}
