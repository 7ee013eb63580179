// fixture-controller: the shell around avf::fixture::VirtualFixture. Threads (docs/fixture.md):
//   RobotState listener   the control thread: the middleware's thread that delivers the
//                         states runs the law itself (no hand-off to another thread, so
//                         no wake-up between a state and its answer). It takes every
//                         state that has arrived, answers the newest (the older ones are
//                         counted as skipped), takes the newest path, activation and
//                         parameters through non-blocking hand-offs, writes the
//                         FixtureCommand with the state's seq and queues the telemetry
//                         (dropped and counted when full). On its first state it applies
//                         fixture.realtime to itself (SCHED_FIFO, CPU). It never
//                         allocates, locks, logs, throws or frees;
//   fc-telemetry          normal priority: writes FixtureState in batches every 10 ms,
//                         frees released paths, logs what the real-time switch did;
//   other listeners       build paths and check live parameter requests against the
//                         bounds and the robot's force budget (fixture::LiveParameters),
//                         answer them (CommandReply), then hand them over.
#include <pthread.h>

#include <cmath>
#include <thread>

#include "avf/core/latest.hpp"
#include "avf/core/periodic_loop.hpp"
#include "avf/dds/command_responder.hpp"
#include "avf/dds/fixture_msg.hpp"
#include "avf/dds/path_msg.hpp"
#include "avf/dds/service.hpp"
#include "avf/dds/session_msg.hpp"
#include "avf/fixture/controller_params.hpp"
#include "avf/fixture/live_parameters.hpp"
#include "avf/fixture/path_handoff.hpp"
#include "avf/fixture/telemetry_queue.hpp"

namespace avf {
namespace {

namespace fdds = eprosima::fastdds::dds;

struct ActivationBox {
  double gamma = 0;
  bool clutch_open = false;
  std::int64_t received_ns = 0;  // monotonic
};

// 8 s of telemetry at 1 kHz (about 2 s in a 4x lockstep run) before a sample is dropped
// (counted in telemetry_dropped; the logger records the gap). 512 (0.13 s at 4x) was too
// few for a loaded 2-core CI machine: 94 FixtureStates of one trial lost while every
// control topic arrived whole. 8192 x 360 B, about 3 MB, allocated once at start.
using TelemetryQueue = fixture::TelemetryQueue<dds::FixtureTelemetry, 8192>;
// fc-telemetry writes what has queued up every 10 ms (10 to 40 samples): the asynchronous
// writer then sends them together in a few datagrams, so experiment-logger wakes once
// per batch instead of once per tick.
constexpr auto kTelemetryPeriod = std::chrono::milliseconds(10);

void run(ServiceContext& ctx, fixture::ControllerParams& p) {
  dds::Writer<msg::FixtureCommand> command_writer(ctx.participant());
  dds::Writer<msg::FixtureState> state_writer(ctx.participant());
  dds::Writer<msg::FixtureParameters> parameter_writer(ctx.participant());
  dds::Writer<msg::CommandReply> reply_writer(ctx.participant());  // answers to parameter requests
  auto& answered = ctx.counter("commands_sent");
  auto& states_skipped = ctx.counter("states_skipped");
  auto& telemetry_dropped = ctx.counter("telemetry_dropped");
  auto& paths_applied = ctx.counter("paths_applied");
  auto& paths_rejected = ctx.counter("paths_rejected");
  auto& params_rejected = ctx.counter("parameters_rejected");
  auto& inputs_rejected = ctx.counter("states_rejected");

  // The set in force: the configuration's, or the one a restart resumes from the state file.
  std::mutex params_mutex;
  fixture::LiveParameters live(p.fixture);
  if (const auto note = live.resume(p.state_file); !note.empty()) ctx.log().info("{}", note);
  fixture::VirtualFixture vf;
  vf.configure(live.in_force());  // bounds checked with the file or on resume
  // false while the set in force exceeds the robot's budget: no force is rendered.
  std::atomic<bool> within_budget{true};
  // DEGRADED until robot-driver's budget is known: live requests are refused meanwhile.
  std::atomic<bool> have_budget{false};

  fixture::PathHandoff paths;
  Latest<ActivationBox> activation_box;
  Latest<fixture::FixtureParams> params_box;
  auto telemetry = std::make_unique<TelemetryQueue>();
  std::atomic<bool> fixture_on{p.enabled_at_start};
  msg::FixtureParameters params_msg;
  dds::params_to_msg(live.in_force(), live.revision(), params_msg);
  parameter_writer.write(params_msg);  // latched: shows every reader what is in force
  const auto activation_timeout_ns = static_cast<std::int64_t>(p.activation_timeout_s * 1e9);

  // fixture.realtime for the thread that delivers the states; fc-telemetry logs what it
  // did (the control thread never logs).
  ThreadRealtime control_realtime(p.realtime());

  std::jthread telemetry_writer([&](std::stop_token stop) {
    pthread_setname_np(pthread_self(), "fc-telemetry");
    dds::FixtureTelemetry tick;
    msg::FixtureState state;
    RealtimeReport rt;
    auto drain = [&] {
      while (telemetry->try_pop(tick)) {
        dds::to_msg(tick, state);
        state_writer.write(state);
      }
    };
    while (!stop.stop_requested()) {
      drain();
      paths.collect();  // paths the control thread let go of are freed here
      if (control_realtime.take_report(rt)) {
        for (const auto& a : rt.applied) ctx.log().info("control thread real-time: {}", a);
        for (const auto& f : rt.failed) ctx.log().warn("control thread real-time: {}", f);
      }
      std::this_thread::sleep_for(kTelemetryPeriod);
    }
    drain();
  });

  // The control thread's state: touched by the RobotState listener only. From its first
  // state on: no allocation, no blocking lock, no logging, no exception, no free.
  fixture::PathHandoff::Entry path;
  ActivationBox activation;
  fixture::FixtureParams next;
  fixture::FixtureInput in;
  dds::RobotStateSample robot;
  dds::FixtureTelemetry tick;
  msg::FixtureCommand command;
  std::uint64_t activation_seen = 0, params_seen = 0, batch = 0;
  auto control = [&] {
    control_realtime.apply_here("fc-control");  // allocates once per thread, before its first answer
    // States that came together: only the newest is answered; the others were not.
    if (batch > 1) states_skipped.fetch_add(static_cast<std::int64_t>(batch - 1), std::memory_order_relaxed);
    batch = 0;
    if (paths.try_take(path)) vf.set_path(path.path.get());
    activation_box.try_take(activation, activation_seen);
    if (params_box.try_take(next, params_seen) && !vf.try_configure(next)) params_rejected.fetch_add(1);
    const bool fresh = monotonic_ns() - activation.received_ns < activation_timeout_ns;
    dds::to_input(robot, fresh ? activation.gamma : 0.0, fresh && activation.clutch_open,
                  fixture_on.load(std::memory_order_relaxed) && within_budget.load(std::memory_order_relaxed) &&
                      (!p.require_robot_enable || robot.enabled),
                  in);
    vf.update(in, tick.out);
    if (tick.out.input_rejected) inputs_rejected.fetch_add(1, std::memory_order_relaxed);
    dds::to_msg(tick.out, robot.stamp_ns, robot.seq, path.label.version, command);
    command_writer.write(command);
    answered.fetch_add(1, std::memory_order_relaxed);
    tick.stamp_ns = robot.stamp_ns;
    tick.seq = robot.seq;
    tick.path = path.label;
    tick.gamma = in.gamma;
    if (!telemetry->try_push(tick)) telemetry_dropped.fetch_add(1, std::memory_order_relaxed);
  };
  dds::Reader<msg::RobotState> state_reader(
      ctx.participant(),
      [&](const msg::RobotState& m, const auto&) {
        dds::from_msg(m, robot);
        ++batch;
      },
      control);

  std::mutex status_mutex;
  std::string status = "no path: rendering no force";
  dds::Reader<msg::Path> path_reader(ctx.participant(), [&](const msg::Path& m, const auto&) {
    if (m.version() == 0 || m.samples().empty()) {  // "no active path"
      paths.publish(nullptr, "", 0);
      std::lock_guard lock(status_mutex);
      status = "no path: rendering no force";
      return;
    }
    try {
      auto built = std::make_shared<const path::Path>(dds::path_from_msg(m));
      const double length = built->length();
      paths.publish(std::move(built), m.path_id().to_string(), m.version());
      paths_applied.fetch_add(1);
      std::lock_guard lock(status_mutex);
      status = "path " + m.path_id().to_string() + " v" + std::to_string(m.version()) + ", " +
               std::to_string(length) + " m";
    } catch (const path::PathError& e) {
      paths_rejected.fetch_add(1);
      ctx.diagnostic(msg::DIAG_ERROR, "path_rejected",
                     "path " + m.path_id().to_string() + " v" + std::to_string(m.version()) +
                         " rejected, keeping the previous one: " + e.what());
    }
  });
  dds::Reader<msg::Activation> activation_reader(
      ctx.participant(), [&](const msg::Activation& a, const auto&) {
        activation_box.put({a.gamma(), a.clutch_open() && !a.stale(), monotonic_ns()});
      });
  // Applies an accepted outcome: the control thread takes the set, every reader sees it.
  // Called with params_mutex held.
  auto put_in_force = [&] {
    params_box.put(live.in_force());
    within_budget.store(live.renders());
    dds::params_to_msg(live.in_force(), live.revision(), params_msg);
    parameter_writer.write(params_msg);
    if (p.state_file.empty()) return;
    try {
      live.save(p.state_file);
    } catch (const std::exception& e) {
      ctx.diagnostic(msg::DIAG_WARN, "parameters_not_saved", e.what());
    }
  };
  auto refused = [&](const std::string& text) {
    params_rejected.fetch_add(1);
    ctx.diagnostic(msg::DIAG_ERROR, "parameters_rejected", text);
  };
  dds::Reader<msg::ForceBudget> budget_reader(ctx.participant(), [&](const msg::ForceBudget& m, const auto&) {
    std::lock_guard lock(params_mutex);
    const auto o = live.set_budget(dds::budget_from_msg(m));
    within_budget.store(live.renders());
    have_budget.store(live.has_budget());
    const std::string text = dds::outcome_text(o.message, o.issues);
    if (o.ok) ctx.log().info("force budget: |f_ve| <= {} N, k <= {:.0f} N/m, d <= {:.0f} N*s/m: {}", m.f_ve_limit(),
                             m.k_max(), m.d_max(), text);
    else ctx.diagnostic(msg::DIAG_ERROR, "parameters_exceed_budget", text);
  });
  dds::ReplyCache parameter_requests;
  const auto own_writer = parameter_writer.raw().get_instance_handle();
  dds::Reader<msg::FixtureParameters> parameter_reader(
      ctx.participant(), [&](const msg::FixtureParameters& m, const fdds::SampleInfo& info) {
        if (info.publication_handle == own_writer) return;  // our own set in force
        if (m.request_id() == 0) {
          refused("a parameter set without request_id was ignored (revision " + std::to_string(m.revision()) +
                  "): a request carries a request_id and gets a reply (docs/topics.md)");
          return;
        }
        msg::CommandReply earlier;
        switch (parameter_requests.begin(m.request_id(), &earlier)) {
          case dds::ReplyCache::Seen::kAnswered: reply_writer.write(earlier); return;  // a retry
          case dds::ReplyCache::Seen::kPending: return;
          case dds::ReplyCache::Seen::kNew: break;
        }
        std::lock_guard lock(params_mutex);
        const auto o = live.request(dds::params_from_msg(m, live.in_force()), m.revision());
        const std::string text = dds::outcome_text(o.message, o.issues);
        if (o.ok) {
          put_in_force();
          ctx.log().info("parameters {} (from {})", text, m.requester().to_string());
        } else {
          refused(text);
        }
        const auto reply = dds::reply_to(m.request_id(), "fixture-controller", o.ok, text);
        parameter_requests.answer(reply);
        reply_writer.write(reply);
      });
  dds::CommandResponder commands(
      ctx.participant(), "fixture-controller", {msg::COMMAND_FIXTURE_ENABLE, msg::COMMAND_PARAMETERS_RESET},
      [&](const msg::SessionCommand& c) -> std::optional<dds::CommandResponder::Answer> {
        if (c.kind() == msg::COMMAND_PARAMETERS_RESET) {
          std::lock_guard lock(params_mutex);
          const auto o = live.reset();
          const std::string text = dds::outcome_text(o.message, o.issues);
          if (o.ok) put_in_force(); else refused(text);
          return dds::CommandResponder::Answer{o.ok, "parameters reset to the configuration: " + text};
        }
        if (!std::isfinite(c.value()) || (c.value() != 0.0 && c.value() != 1.0)) {
          return dds::CommandResponder::Answer{false, "fixture-enable takes value 1 (on) or 0 (off), got " +
                                                          std::to_string(c.value())};
        }
        fixture_on.store(c.value() != 0.0);
        const char* text = c.value() != 0.0 ? "fixture on" : "fixture off";
        ctx.log().info("{}", text);
        return dds::CommandResponder::Answer{true, text};
      },
      [&](const msg::SessionCommand&, const std::string& why) { ctx.diagnostic(msg::DIAG_WARN, "command_refused", why); });

  auto state_line = [&](msg::ProcessState& state) {
    std::lock_guard lock(status_mutex);
    const bool budget_ok = within_budget.load();
    const bool budget_known = have_budget.load();
    state = budget_ok && budget_known ? msg::PROCESS_RUNNING : msg::PROCESS_DEGRADED;
    return std::string(budget_known ? "" : "no force budget from robot-driver yet: live parameters refused; ") +
           (budget_ok ? "" : "parameters exceed the force budget: no force; ") +
           std::string(fixture_on ? "" : "fixture off; ") + status;
  };
  msg::ProcessState state{};
  std::string line = state_line(state);
  ctx.ready(line, state);
  while (ctx.wait_for_stop(std::chrono::milliseconds(200))) {
    line = state_line(state);
    ctx.set_state(state, line);
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::fixture::ControllerParams>("fixture-controller", argc, argv, avf::run);
}
