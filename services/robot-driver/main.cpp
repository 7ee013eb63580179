// robot-driver: owns the control clock and the robot backend. Each tick k:
//   sense(k) -> publish RobotState(k) -> wait for FixtureCommand(k) (and, in simulation,
//   HandWrench(k)) -> act(): watchdog, safety stage, hierarchical controller, torque out.
// The tick is avf::robot::Driver, the rules for its inputs are TickInputs, PedalGate,
// HandWrenchHold and SimResetRequest (common/robot, no DDS). This file is the shell: the
// clock (real time on absolute deadlines, or lockstep), the topics, the backend, threads.
// ARCHITECTURE.md (Timing), docs/robot.md (section "robot-driver").
//
// Threads: the control thread (this one; SCHED_FIFO and the CPU pin when configured)
// runs the ticks and only hands off through mailboxes and atomics. The service thread
// (normal priority, created before the real-time switch so it inherits neither) answers
// COMMAND_SIM_RESET_ROBOT and turns the driver's mode into the heartbeat's state. DDS
// listeners copy into mailboxes.
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <thread>

#include "avf/core/escape.hpp"
#include "avf/core/mailbox.hpp"
#include "avf/dds/command_responder.hpp"
#include "avf/dds/service.hpp"
#include "avf/dds/types.hpp"
#include "avf/robot/input_drop.hpp"
#include "avf/robot/mode_signal.hpp"
#include "avf/robot/service_params.hpp"
#include "avf/dds/driver_heartbeat.hpp"
#include "avf/dds/robot_msg.hpp"

namespace avf {
namespace {

// How often a tick's wait looks at its peers' liveliness (ResponderPresence).
constexpr std::int64_t kLivelinessSlice_ns = 20'000'000;

// COMMAND_SIM_DROP_INPUT: a refusal with its reason, or nullopt (accepted; the reply comes
// when the window has ended, with the ticks and the count).
std::optional<dds::CommandResponder::Answer> drop_input_answer(const msg::SessionCommand& c,
                                                               const robot::DriverServiceParams& p, bool simulation,
                                                               robot::InputDrop& drop) {
  using Answer = dds::CommandResponder::Answer;
  if (!simulation || !p.fault_injection) {
    return Answer{false, "sim-drop-input: fault injection is off; it needs the sim backend and "
                         "robot_driver.sim.fault_injection true in robot-driver's configuration"};
  }
  robot::DriverInput input{};
  if (!robot::parse_driver_input(c.text(), input)) {
    return Answer{false, "sim-drop-input: text must name an input: fixture_command, hand_wrench or pedal (got \"" +
                             escaped(c.text(), 40) + "\")"};
  }
  const double ticks = std::isfinite(c.value()) ? std::round(c.value() / p.driver.period_s) : 0.0;
  if (!(ticks >= 1.0 && c.value() <= 10.0)) {
    return Answer{false, "sim-drop-input: value must be the seconds to drop, at least one period (" +
                             std::to_string(p.driver.period_s) + " s) and at most 10 s; got " +
                             std::to_string(c.value())};
  }
  if (!drop.request(c.command_id(), input, static_cast<std::uint64_t>(ticks))) {
    return Answer{false, "sim-drop-input: a window of discarded samples is still running; wait for its reply"};
  }
  return std::nullopt;
}

void run(ServiceContext& ctx, robot::DriverServiceParams& p) {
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
  // The force budget every fixture command must keep (docs/fixture.md, "One force budget").
  const double tip_mass = robot::tip_mass_min(driver.kinematics());
  if (!std::isfinite(tip_mass) || tip_mass <= 0) {
    throw std::runtime_error("robot-driver cannot start: the model's inertia at the start pose gives no finite "
                             "effective mass at the tool tip (singular mass matrix)");
  }
  const robot::ForceBudget budget = robot::force_budget(p.driver, tip_mass);
  const bool lockstep = p.lockstep(), simulation = p.backend == "sim";
  ctx.log().info("backend {}, clock {}, period {} ms, enable {}, trocar ({:.3f}, {:.3f}, {:.3f}) m", p.backend,
                 p.clock, 1e3 * p.driver.period_s, p.enable_source, driver.trocar_point().x(),
                 driver.trocar_point().y(), driver.trocar_point().z());

  DriverHeartbeat heartbeat(ctx);

  // The tick whose state was published last: an input for an earlier tick arrived after
  // its tick had gone on (late).
  std::atomic<std::uint64_t> current_tick{0};
  Mailbox<robot::FixtureCommandSample> commands;
  Mailbox<robot::HandWrenchSample> wrenches;
  Mailbox<robot::PedalSample> pedal;
  robot::HandWrenchHold hand;
  hand.configure(p.hand_wrench());
  robot::PedalGate pedal_gate;
  pedal_gate.configure(p.pedal_gate());
  robot::SimResetRequest reset;
  robot::ModeSignal mode_signal;
  robot::InputDrop drop;  // robot_driver.sim.fault_injection: COMMAND_SIM_DROP_INPUT
  // Each FAULT entry's cause, from the control thread to a diagnostic (service thread).
  Mailbox<robot::FaultCause> faults;
  std::uint32_t faults_seen = faults.events();

  // Every DDS entity and the service thread before the real-time switch below.
  dds::Writer<msg::RobotState> state_writer(ctx.participant());
  // The input listeners hand the control thread what each tick waits for: with
  // realtime.fifo_priority set they run SCHED_FIFO one below it, on realtime.cpu, so that
  // a command or a wrench is not kept waiting behind the lab's other processes.
  ThreadRealtime input_realtime(robot::input_listener_realtime(p.realtime()));
  dds::Reader<msg::FixtureCommand> cmd_reader(ctx.participant(), [&](const msg::FixtureCommand& c, const auto&) {
    input_realtime.apply_here("rd-input");
    if (drop.discard(robot::DriverInput::kFixtureCommand, c.seq())) return;
    if (c.seq() < current_tick.load(std::memory_order_acquire)) heartbeat.late_commands->fetch_add(1);
    commands.put(to_sample(c));
  });
  dds::Reader<msg::HandWrench> wrench_reader(ctx.participant(), [&](const msg::HandWrench& w, const auto&) {
    input_realtime.apply_here("rd-input");
    if (drop.discard(robot::DriverInput::kHandWrench, w.seq())) return;
    if (w.seq() < current_tick.load(std::memory_order_acquire)) heartbeat.late_hand_wrenches->fetch_add(1);
    const robot::HandWrenchSample s = to_sample(w);
    if (hand.accept(s)) wrenches.put(s); else heartbeat.rejected_hand_wrenches->fetch_add(1);
  });
  dds::Reader<msg::Pedal> pedal_reader(ctx.participant(), [&](const msg::Pedal& m, const auto&) {
    if (drop.discard(robot::DriverInput::kPedal, current_tick.load(std::memory_order_acquire))) return;
    pedal.put(to_sample(m, monotonic_ns()));
  });
  dds::Writer<msg::ForceBudget> budget_writer(ctx.participant());
  budget_writer.write(budget_to_msg(budget, wall_clock_ns()));  // latched
  ctx.log().info("force budget: |f_ve| <= {} N, rate <= {} N/s, reject above {} N; tip mass >= {:.3f} kg, so "
                 "k <= {:.0f} N/m and d <= {:.0f} N*s/m at {} ms",
                 budget.f_ve_limit, budget.f_ve_rate_limit, budget.f_ve_reject, budget.tip_mass_min, budget.k_max,
                 budget.d_max, 1e3 * budget.period_s);
  // The reset is carried out by the control loop; the service thread answers it.
  dds::CommandResponder command_responder(
      ctx.participant(), "robot-driver", {msg::COMMAND_SIM_RESET_ROBOT, msg::COMMAND_SIM_DROP_INPUT},
      [&](const msg::SessionCommand& c) -> std::optional<dds::CommandResponder::Answer> {
        if (c.kind() == msg::COMMAND_SIM_DROP_INPUT) return drop_input_answer(c, p, simulation, drop);
        if (!simulation) return dds::CommandResponder::Answer{false, "sim-reset-robot: only the sim backend resets"};
        reset.request(c.command_id());
        return std::nullopt;
      },
      [&](const msg::SessionCommand&, const std::string& why_refused) {
        ctx.diagnostic(msg::DIAG_WARN, "command_refused", why_refused);
      });
  // Declared after what it uses: stopped and joined first (also when the loop ends
  // through stop_after_ticks, without a stop request). Sleeps rather than
  // ctx.wait_for_stop(), which would feed the watchdog for the control loop.
  std::jthread service_thread([&](std::stop_token stop) {
    pthread_setname_np(pthread_self(), "rd-service");
    while (!stop.stop_requested() && !ctx.stop_requested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      if (robot::DriverMode m{}; mode_signal.changed(m)) heartbeat.set_mode(m);
      if (RealtimeReport r; input_realtime.take_report(r)) {
        for (const auto& a : r.applied) ctx.log().info("input listener real-time: {}", a);
        for (const auto& f : r.failed) ctx.log().warn("input listener real-time: {}", f);
      }
      if (robot::InputDrop::Done d; drop.take_done(d)) {
        const std::string text = "fault injection: discarded " + std::to_string(d.discarded) + " " +
                                 robot::to_string(d.input) + " samples of ticks " + std::to_string(d.from_tick) +
                                 ".." + std::to_string(d.until_tick - 1);
        ctx.log().warn("{}", text);
        command_responder.reply(d.command_id, true, text);
      }
      if (robot::FaultCause c; faults.events() != faults_seen && faults.read(c)) {
        faults_seen = faults.events();
        const std::string text = robot::fault_text(c, simulation);
        ctx.diagnostic(msg::DIAG_ERROR, "robot_fault", text);
        if (mode_signal.current() == robot::DriverMode::kFault) heartbeat.set_fault(text);
      }
      std::uint64_t id = 0;
      robot::SimResetRequest::Outcome o{};
      if (!reset.take_outcome(id, o)) continue;
      const std::string text = reset.message(o);
      command_responder.reply(id, o == robot::SimResetRequest::Outcome::kDone, text);
      ctx.log().info("sim reset: {}", text);
    }
  });

  const auto rt = apply_realtime(p.realtime());
  for (const auto& a : rt.applied) ctx.log().info("real-time: {}", a);
  for (const auto& f : rt.failed) ctx.log().warn("real-time: {}", f);

  msg::RobotState state;
  const auto period_ns = static_cast<std::int64_t>(std::llround(p.driver.period_s * 1e9));
  // The per-tick wait for each input: shortened while its publisher is gone (lockstep).
  robot::ResponderPresence command_presence, wrench_presence;
  command_presence.configure(p.input_presence());
  wrench_presence.configure(p.input_presence());
  PeriodicLoop loop(period_ns);
  ctx.attach_loop(&loop);
  ctx.ready(std::string(lockstep ? "lockstep" : "real-time") + " " + p.backend + ": publishing robot state");
  robot::TickInputs inputs;
  robot::FixtureCommandSample cmd{};
  robot::HandWrenchSample wrench{};
  const auto wrench_expected = [&] { return p.wait_hand_wrench && wrench_reader.matched_writers() > 0; };
  bool answered = false, sensed_first = false;
  {
    const std::int64_t give_up = monotonic_ns() + static_cast<std::int64_t>(p.wait_for_peers_s * 1e9);
    while ((cmd_reader.matched_writers() == 0 || state_writer.matched_readers() == 0) &&
           monotonic_ns() < give_up && ctx.wait_for_stop(std::chrono::milliseconds(10))) {
    }
    // Handshake on tick 0: discovery is not symmetric, so the first states can reach a
    // peer that has not matched yet. Repeat state 0 every 10 ms until its command (and,
    // with a hand-wrench publisher, its wrench) is back; the run then starts with its peers.
    if (cmd_reader.matched_writers() > 0) {
      driver.sense(0);
      sensed_first = true;
      fill_state(driver.snapshot(), state);
      state.missed_inputs(0);
      while (!answered && monotonic_ns() < give_up && !ctx.stop_requested()) {
        ctx.alive();
        state_writer.write(state);
        answered = inputs.wait_tick_zero(commands, cmd, wrenches, wrench, wrench_expected, monotonic_ns() + 10'000'000);
      }
    }
    if (!answered)
      ctx.log().warn("no fixture command answered the first state within {} s: starting without one",
                     p.wait_for_peers_s);
  }
  loop.start();

  std::uint32_t missed_inputs = 0;  // of the previous tick, published with the next state
  const auto stop_after = static_cast<std::uint64_t>(p.stop_after_ticks);
  std::uint64_t seq = 0;
  for (; !ctx.stop_requested() && (stop_after == 0 || seq < stop_after); ++seq) {
    const std::int64_t tick_start = lockstep ? loop.mark_tick() : loop.wait_next();
    ctx.alive();
    drop.begin_tick(seq);  // a requested window of discarded input samples starts or ends here
    if (seq > 0 || !sensed_first) driver.sense(seq);
    fill_state(driver.snapshot(), state);
    state.missed_inputs(missed_inputs);
    state.pose_resets(reset.pose_resets());
    current_tick.store(seq, std::memory_order_release);
    if (seq > 0 || !answered) state_writer.write(state);  // state 0 was answered in the handshake

    inputs.begin(seq, wrench_expected());
    command_presence.observe_alive(cmd_reader.alive_writers());
    wrench_presence.observe_alive(wrench_reader.alive_writers());
    command_presence.begin_tick(cmd_reader.matched_writers(), commands.events());
    wrench_presence.begin_tick(wrench_reader.matched_writers(), wrenches.events());
    inputs.wait_watching(commands, cmd, wrenches, wrench, tick_start, command_presence, wrench_presence,
                         [&] { return cmd_reader.alive_writers(); }, [&] { return wrench_reader.alive_writers(); },
                         kLivelinessSlice_ns);
    command_presence.end_tick(inputs.have_command(), commands.events());
    wrench_presence.end_tick(!inputs.wrench_missed(), wrenches.events());
    switch (hand.update(inputs.have_wrench(), seq)) {
      case robot::HandWrenchHold::Action::kApply:
        plant.set_hand_wrench(Eigen::Vector3d(wrench.force), Eigen::Vector3d(wrench.torque));
        break;
      case robot::HandWrenchHold::Action::kRelease: plant.set_hand_wrench(Eigen::Vector3d::Zero()); break;
      case robot::HandWrenchHold::Action::kHold: break;
    }
    if (inputs.wrench_missed()) heartbeat.missed_hand_wrenches->fetch_add(1);
    missed_inputs = inputs.missed_inputs();
    robot::PedalSample ps{};
    const bool enable = pedal_gate.update(pedal.read(ps) ? &ps : nullptr, driver.snapshot().stamp_ns, monotonic_ns());
    const std::uint64_t fault_entries = driver.counters().fault_entries;
    driver.act(inputs.command_input(cmd), enable);
    if (driver.counters().fault_entries != fault_entries) faults.put(driver.fault_cause());

    // Between this tick and the next: a requested reset of the simulated robot (also the
    // simulation's way out of a FAULT).
    reset.perform_pending(simulation, driver.mode(), enable, [&] {
      plant.reposition();
      return driver.restart();
    });

    heartbeat.store(driver.counters());
    mode_signal.publish(driver.mode());
  }
  const robot::DriverCounters& dc = driver.counters();
  ctx.log().info(
      "stopped after {} ticks: missed_commands {} late_commands {} rejected_commands {} "
      "missed_hand_wrenches {} late_hand_wrenches {} rejected_hand_wrenches {} safe_mode_entries {} "
      "fault_entries {} fault_clears {} torque_rate_limited_ticks {} joint_limit_ticks {}",
      seq, dc.missed_commands, heartbeat.late_commands->load(), dc.rejected_commands,
      heartbeat.missed_hand_wrenches->load(), heartbeat.late_hand_wrenches->load(),
      heartbeat.rejected_hand_wrenches->load(), dc.safe_mode_entries, dc.fault_entries, dc.fault_clears,
      dc.torque_rate_limited,
      dc.position_limit_ticks);
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::robot::DriverServiceParams>("robot-driver", argc, argv, avf::run);
}
