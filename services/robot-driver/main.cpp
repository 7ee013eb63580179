// robot-driver: owns the 1 kHz clock. Each tick publishes RobotState(k), waits up to a
// configured part of the period for the FixtureCommand carrying seq k, validates it,
// and enters safe mode after too many missed ticks (ARCHITECTURE.md, Timing).
// The robot model, controller and simulation backend arrive with issue 4; until then
// the state is the configured rest pose.
#include <cmath>
#include <condition_variable>

#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  double period_s = 0.001;
  double command_wait_fraction = 0.5;
  std::int64_t missed_ticks_to_safe = 20;
  double max_fixture_force = 20.0;
  double q_rest[8] = {0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0, 0.10};
  bool lock_memory = false;
  std::int64_t fifo_priority = 0;
  std::int64_t cpu = -1;

  void declare(avf::config::Section& top) {
    top.section("robot_driver", "robot-driver", [this](avf::config::Section& s) {
      s.number("period_s", period_s, {.min = 1e-4, .max = 0.1}, "s", "control period");
      s.number("command_wait_fraction", command_wait_fraction, {.min = 0.0, .max = 0.9}, "",
               "part of the period to wait for the fixture command of the current tick");
      s.integer("missed_ticks_to_safe", missed_ticks_to_safe, {.min = 1, .max = 10000}, "ticks",
                "consecutive ticks without a fresh command before safe mode");
      s.number("max_fixture_force", max_fixture_force, {.min = 0.0, .max = 100.0, .min_exclusive = true},
               "N", "a command with a larger |f_ve| is rejected");
      s.numbers("q_rest", q_rest, 8, {}, "rad, m", "rest joint configuration");
      s.section("realtime", "real-time set-up", [this](avf::config::Section& r) {
        r.boolean("lock_memory", lock_memory, "mlockall at start");
        r.integer("fifo_priority", fifo_priority, {.min = 0, .max = 99}, "",
                  "SCHED_FIFO priority of the control thread (0: normal scheduling)");
        r.integer("cpu", cpu, {.min = -1, .max = 1023}, "", "pin the control thread to a CPU (-1: no)");
      });
    });
  }
};

bool command_valid(const avf::msg::FixtureCommand& c, double max_force) {
  double n2 = 0;
  for (double f : c.f_ve()) {
    if (!std::isfinite(f)) return false;
    n2 += f * f;
  }
  return std::sqrt(n2) <= max_force;
}

void run(avf::ServiceContext& ctx, Params& p) {
  dds::Writer<msg::RobotState> state_writer(ctx.participant());

  std::mutex cmd_mutex;
  std::condition_variable cmd_cv;
  msg::FixtureCommand latest_cmd;
  bool have_cmd = false;
  auto& rejected = ctx.counter("rejected_commands");
  auto& late = ctx.counter("late_commands");
  auto& missed = ctx.counter("missed_commands");
  auto& safe_entries = ctx.counter("safe_mode_entries");
  dds::Reader<msg::FixtureCommand> cmd_reader(
      ctx.participant(), [&](const msg::FixtureCommand& c, const auto&) {
        if (!command_valid(c, p.max_fixture_force)) {
          rejected.fetch_add(1);
          return;
        }
        {
          std::lock_guard lock(cmd_mutex);
          latest_cmd = c;
          have_cmd = true;
        }
        cmd_cv.notify_one();
      });
  dds::Reader<msg::Pedal> pedal_reader(ctx.participant(), [](const msg::Pedal&, const auto&) {});
  dds::Reader<msg::HandWrench> wrench_reader(ctx.participant(),
                                             [](const msg::HandWrench&, const auto&) {});

  const auto rt = apply_realtime({.lock_memory = p.lock_memory,
                                  .fifo_priority = static_cast<int>(p.fifo_priority),
                                  .cpu = static_cast<int>(p.cpu)});
  for (const auto& a : rt.applied) ctx.log().info("real-time: {}", a);
  for (const auto& f : rt.failed) ctx.log().warn("real-time: {}", f);

  msg::RobotState state;
  for (std::size_t i = 0; i < 8; ++i) state.q()[i] = p.q_rest[i];
  state.tool_axis({0.0, 0.0, -1.0});
  state.mode(msg::ROBOT_MODE_IDLE);

  const auto period_ns = static_cast<std::int64_t>(p.period_s * 1e9);
  const auto wait_ns = static_cast<std::int64_t>(p.command_wait_fraction * static_cast<double>(period_ns));
  PeriodicLoop loop(period_ns);
  ctx.attach_loop(&loop);
  ctx.ready("publishing robot state");
  loop.start();
  std::int64_t consecutive_missed = 0;
  const std::int64_t t0 = monotonic_ns();
  for (std::uint64_t seq = 0; !ctx.stop_requested(); ++seq) {
    const std::int64_t deadline = loop.wait_next();
    ctx.alive();
    state.stamp_ns(deadline - t0);
    state.seq(seq);
    state_writer.write(state);

    std::unique_lock lock(cmd_mutex);
    const bool fresh = cmd_cv.wait_until(
        lock, std::chrono::steady_clock::time_point(std::chrono::nanoseconds(deadline + wait_ns)),
        [&] { return have_cmd && latest_cmd.seq() == seq; });
    lock.unlock();
    if (fresh) {
      consecutive_missed = 0;
      if (state.mode() == msg::ROBOT_MODE_SAFE) state.mode(msg::ROBOT_MODE_IDLE);
    } else {
      late.fetch_add(1);
      if (++consecutive_missed == p.missed_ticks_to_safe) {
        missed.fetch_add(1);
        safe_entries.fetch_add(1);
        state.mode(msg::ROBOT_MODE_SAFE);
      }
    }
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("robot-driver", argc, argv, avf::run);
}
