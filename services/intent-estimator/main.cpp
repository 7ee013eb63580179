// intent-estimator: EMG frames in, the activation gamma and the clutch decision out
// (paper Sec. III-A/B). A thin shell around avf::emg::EmgProcessor: every sample of a
// frame is processed in the frame listener; a 20 ms timer checks for a stale stream.
// Calibration (vfctl emg calibrate rest|mvc --seconds N) is recorded from the live
// stream by avf::emg::CalibrationSession, persisted to the configured file and published
// latched, so a restarted estimator resumes with it. Until a calibration exists the
// clutch stays closed. Each recording is announced on the same latched Calibration when
// it starts (the prompt: rest or MVC, its lead-in and window) and again when it ends
// (PROMPT_NONE): the console and sim-operator's simulated surgeon act on that, never on
// the command, which they may not have heard. The messages are converted by
// avf/dds/emg_msg.hpp.
#include "avf/core/resource_check.hpp"
#include "avf/dds/command_responder.hpp"
#include "avf/dds/emg_msg.hpp"
#include "avf/dds/service.hpp"
#include "avf/dds/session_msg.hpp"
#include "avf/emg/calibration_session.hpp"
#include "avf/emg/emg_processor.hpp"
#include "avf/emg/offline.hpp"

namespace avf {
namespace {

struct Params {
  emg::EmgPipelineParams pipeline;
  void declare(config::Section& top) {
    top.section("intent", "intent-estimator", [this](config::Section& s) { pipeline.declare(s); });
  }
  // The calibration file is written after each calibration: its directory must be
  // writable. A damaged saved calibration is not a configuration error: the start
  // reports it and the clutch stays off until the next calibration.
  std::vector<config::Issue> check_resources() const {
    const auto& file = pipeline.calibration.file;
    if (file.empty()) return {};
    if (const auto problem = config::writable_file_problem(file)) return {{"intent.calibration.file", *problem}};
    return {};
  }
};

void run(ServiceContext& ctx, Params& p) {
  dds::Writer<msg::Activation> activation_writer(ctx.participant());
  dds::Writer<msg::Calibration> calibration_writer(ctx.participant());
  auto& frames = ctx.counter("emg_frames_received");
  auto& transitions = ctx.counter("clutch_transitions");
  auto& lost = ctx.counter("emg_samples_lost");

  std::mutex mutex;  // processor, calibration session and pending command (listener vs timer)
  emg::EmgProcessor processor;
  processor.configure(p.pipeline.processing);
  emg::CalibrationSession calibration(p.pipeline);
  msg::Calibration cal_msg;  // the calibration in use and the recording under way (the mutex's)
  auto publish_calibration = [&](const emg::Calibration& c) {
    dds::calibration_to_msg(c, cal_msg);
    calibration_writer.write(cal_msg);
  };
  std::int64_t last_device_ns = 0;  // of the newest sample processed
  // The recording under way (or none): with the calibration in use, on the latched topic.
  auto announce = [&](const emg::CalibrationPrompt& prompt, std::uint64_t command_id) {
    using Kind = emg::CalibrationRecorder::Kind;
    cal_msg.prompt(!prompt.active ? msg::PROMPT_NONE : prompt.kind == Kind::kMvc ? msg::PROMPT_MVC : msg::PROMPT_REST);
    cal_msg.prompt_command_id(command_id);
    if (prompt.active) {
      cal_msg.prompt_stamp_ns(wall_clock_ns());
      cal_msg.prompt_lead_in_s(prompt.lead_in_s);
      cal_msg.prompt_window_s(prompt.window_s);
      cal_msg.prompt_window_start_ns(last_device_ns + static_cast<std::int64_t>(prompt.lead_in_s * 1e9));
    }
    calibration_writer.write(cal_msg);
  };
  if (const auto r = calibration.load_saved(processor)) {
    if (r->ok) {
      publish_calibration(*r->in_use);
      ctx.log().info("{}", r->message);
    } else {
      ctx.diagnostic(msg::DIAG_ERROR, "calibration_unusable", r->message);
    }
  }

  std::uint64_t pending_id = 0;  // the calibration command being recorded
  emg::ActivationOutput out;
  msg::Activation act;
  std::uint64_t seq = 0;
  std::int64_t last_frame_ns = monotonic_ns();

  auto publish = [&](std::int64_t stamp) {
    act.stamp_ns(stamp);
    act.seq(seq++);
    dds::activation_to_msg(out, act);
    activation_writer.write(act);
    transitions.store(static_cast<std::int64_t>(out.clutch_transitions), std::memory_order_relaxed);
  };
  // A calibration is answered when its recording ends (the frame listener), a refusal at once.
  dds::CommandResponder commands(
      ctx.participant(), "intent-estimator", {msg::COMMAND_EMG_CALIBRATE_REST, msg::COMMAND_EMG_CALIBRATE_MVC},
      [&](const msg::SessionCommand& c) -> std::optional<dds::CommandResponder::Answer> {
        const bool rest = c.kind() == msg::COMMAND_EMG_CALIBRATE_REST;
        std::lock_guard lock(mutex);
        using Kind = emg::CalibrationRecorder::Kind;
        if (const auto refusal = calibration.start(rest ? Kind::kRest : Kind::kMvc, c.value(), c.subject().to_string())) {
          ctx.log().warn("{}", *refusal);
          return dds::CommandResponder::Answer{false, *refusal};
        }
        pending_id = c.command_id();
        const emg::CalibrationPrompt prompt = calibration.prompt();
        announce(prompt, pending_id);
        ctx.log().info("recording {} for {} s: prompt announced, the window opens {} s of stream after it",
                       rest ? "rest" : "MVC", c.value(), prompt.lead_in_s);
        return std::nullopt;
      },
      [&](const msg::SessionCommand&, const std::string& why) { ctx.diagnostic(msg::DIAG_WARN, "command_refused", why); });
  auto reply = [&](std::uint64_t command_id, bool ok, const std::string& text) {
    commands.reply(command_id, ok, text);
    (ok ? ctx.log().info("{}", text) : ctx.log().warn("{}", text));
  };

  dds::Reader<msg::EmgFrame> frame_reader(ctx.participant(), [&](const msg::EmgFrame& f, const auto&) {
    frames.fetch_add(1, std::memory_order_relaxed);
    lost.fetch_add(f.lost_samples(), std::memory_order_relaxed);
    std::lock_guard lock(mutex);
    const std::int64_t now = monotonic_ns();
    last_frame_ns = now;
    for (const auto& s : f.samples()) {
      last_device_ns = s.device_time_ns();
      processor.update(dds::sample_from_msg(s), now, out);
      if (const auto r = calibration.add(out, processor, wall_clock_ns())) {
        if (r->in_use) dds::calibration_to_msg(*r->in_use, cal_msg);
        announce(calibration.prompt(), pending_id);  // the recording ended: with the new calibration, if any
        reply(pending_id, r->ok, r->message);
      }
    }
    publish(f.stamp_ns());
  });
  ctx.ready(processor.calibrated() ? "calibrated" : "no calibration: clutch closed");
  while (ctx.wait_for_stop(std::chrono::milliseconds(20))) {
    std::lock_guard lock(mutex);
    const std::int64_t now = monotonic_ns();
    if (now - last_frame_ns > 20'000'000) {  // no frame for a tick: stale check, tell the fixture
      const bool was_stale = out.stale;
      processor.update_idle(now, out);
      if (out.stale) publish(wall_clock_ns());
      if (out.stale && !was_stale) ctx.log().warn("EMG stream stale: clutch closed");
    }
    std::string status = processor.calibrated() ? "calibrated" : "no calibration: clutch closed";
    if (out.stale) status += "; stream stale";
    if (calibration.recording()) status += "; calibrating " + std::to_string(static_cast<int>(100 * calibration.progress())) + "%";
    ctx.set_state(out.stale ? msg::PROCESS_DEGRADED : msg::PROCESS_RUNNING, status);
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("intent-estimator", argc, argv, avf::run);
}
