// intent-estimator: EMG frames in, the activation gamma and the clutch decision out
// (paper Sec. III-A/B). A thin shell around avf::emg::EmgProcessor: every sample of a
// frame is processed in the frame listener; a 20 ms timer checks for a stale stream.
// Calibration (vfctl emg calibrate rest|mvc --seconds N) is recorded from the live
// stream, persisted to the configured file and published latched, so a restarted
// estimator resumes with it. Until a calibration exists the clutch stays closed.
#include "avf/emg/calibration.hpp"
#include "avf/emg/emg_processor.hpp"
#include "avf/emg/offline.hpp"
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  emg::EmgPipelineParams pipeline;
  void declare(config::Section& top) {
    top.section("intent", "intent-estimator", [this](config::Section& s) { pipeline.declare(s); });
  }
};

void to_msg(const emg::Calibration& c, msg::Calibration& m) {
  m.stamp_ns(c.stamp_ns);
  m.subject(c.subject.substr(0, 63));
  m.valid(true);
  for (std::size_t i = 0; i < emg::kChannels; ++i) {
    m.rest()[i] = c.rest[static_cast<int>(i)];
    m.mvc()[i] = c.mvc[static_cast<int>(i)];
  }
}

void run(ServiceContext& ctx, Params& p) {
  dds::Writer<msg::Activation> activation_writer(ctx.participant());
  dds::Writer<msg::Calibration> calibration_writer(ctx.participant());
  dds::Writer<msg::CommandReply> reply_writer(ctx.participant());
  auto& frames = ctx.counter("emg_frames_received");
  auto& transitions = ctx.counter("clutch_transitions");
  auto& lost = ctx.counter("emg_samples_lost");

  std::mutex mutex;  // processor, recorder and pending command (listener vs timer)
  emg::EmgProcessor processor;
  processor.configure(p.pipeline.processing);
  const auto criteria = p.pipeline.calibration.criteria(p.pipeline.gamma_channels());
  msg::Calibration cal_msg;
  std::optional<emg::Calibration> rest_level;  // rest recorded, waiting for the MVC
  if (!p.pipeline.calibration.file.empty() && std::filesystem::exists(p.pipeline.calibration.file)) {
    try {
      const auto c = emg::load_calibration(p.pipeline.calibration.file, criteria);
      processor.set_calibration(c, criteria);
      to_msg(c, cal_msg);
      calibration_writer.write(cal_msg);
      ctx.log().info("calibration loaded from {}", p.pipeline.calibration.file.string());
    } catch (const std::exception& e) {
      ctx.diagnostic(msg::DIAG_ERROR, "calibration_unusable", e.what());
    }
  }

  emg::CalibrationRecorder recorder;
  std::optional<msg::SessionCommand> pending;  // the calibration command being recorded
  emg::ActivationOutput out;
  emg::EmgFrame frame;
  msg::Activation act;
  std::uint64_t seq = 0;
  std::int64_t last_frame_ns = monotonic_ns();

  auto publish = [&](std::int64_t stamp) {
    act.stamp_ns(stamp);
    act.seq(seq++);
    act.gamma(out.gamma);
    for (std::size_t i = 0; i < emg::kChannels; ++i) {
      act.mav()[i] = out.mav[static_cast<int>(i)];
      act.mav_normalised()[i] = out.mav_normalised[static_cast<int>(i)];
    }
    act.clutch_open(out.clutch_open);
    act.calibrated(out.calibrated);
    act.stale(out.stale);
    act.bad_channels(out.bad_channels);
    act.processing_delay_s(out.processing_delay_s);
    activation_writer.write(act);
    transitions.store(static_cast<std::int64_t>(out.clutch_transitions), std::memory_order_relaxed);
  };
  auto reply = [&](const msg::SessionCommand& c, bool ok, const std::string& text) {
    msg::CommandReply r;
    r.stamp_ns(wall_clock_ns());
    r.command_id(c.command_id());
    r.responder("intent-estimator");
    r.ok(ok);
    r.message(text.substr(0, 511));
    reply_writer.write(r);
    (ok ? ctx.log().info("{}", text) : ctx.log().warn("{}", text));
  };
  // Called with the mutex held when the recorder completes.
  auto finish_calibration = [&] {
    const auto cmd = *pending;
    pending.reset();
    try {
      const auto level = recorder.result();
      if (recorder.kind() == emg::CalibrationRecorder::Kind::kRest) {
        emg::Calibration c;
        c.rest = level;
        rest_level = c;
        reply(cmd, true, "rest recorded; now: vfctl emg calibrate mvc --seconds N");
        return;
      }
      if (!rest_level) throw emg::CalibrationError("MVC recorded before rest", {"record rest first"});
      emg::Calibration c = *rest_level;
      c.mvc = level;
      c.subject = cmd.subject().to_string();
      c.stamp_ns = wall_clock_ns();
      c.smoothing = emg::to_string(p.pipeline.processing.smoothing);
      processor.set_calibration(c, criteria);  // throws with every failing channel
      if (!p.pipeline.calibration.file.empty()) emg::save_calibration(p.pipeline.calibration.file, c);
      to_msg(c, cal_msg);
      calibration_writer.write(cal_msg);
      reply(cmd, true, "calibration in use" + (p.pipeline.calibration.file.empty()
                                                   ? std::string(" (not persisted: intent.calibration.file is empty)")
                                                   : " and saved to " + p.pipeline.calibration.file.string()));
    } catch (const emg::CalibrationError& e) {
      std::string why = e.what();
      for (const auto& r : e.reasons()) why += "; " + r;
      reply(cmd, false, why);
    }
  };

  dds::Reader<msg::EmgFrame> frame_reader(ctx.participant(), [&](const msg::EmgFrame& f, const auto&) {
    frames.fetch_add(1, std::memory_order_relaxed);
    lost.fetch_add(f.lost_samples(), std::memory_order_relaxed);
    std::lock_guard lock(mutex);
    const std::int64_t now = monotonic_ns();
    last_frame_ns = now;
    for (const auto& s : f.samples()) {
      emg::EmgSample sample;
      sample.device_time_ns = s.device_time_ns();
      sample.sample_index = s.sample_index();
      sample.channel = s.channel();
      processor.update(sample, now, out);
      if (recorder.active() && out.warmed_up && recorder.add(out.mav) && pending) finish_calibration();
    }
    publish(f.stamp_ns());
  });
  dds::Reader<msg::SessionCommand> command_reader(ctx.participant(), [&](const msg::SessionCommand& c, const auto&) {
    if (c.kind() != msg::COMMAND_EMG_CALIBRATE_REST && c.kind() != msg::COMMAND_EMG_CALIBRATE_MVC) return;
    std::lock_guard lock(mutex);
    if (pending) {
      reply(c, false, "a calibration recording is already running");
      return;
    }
    if (!(c.value() > 0 && c.value() <= 120)) {
      reply(c, false, "calibration length must be in (0, 120] s, got " + std::to_string(c.value()));
      return;
    }
    recorder.start(c.kind() == msg::COMMAND_EMG_CALIBRATE_REST ? emg::CalibrationRecorder::Kind::kRest
                                                               : emg::CalibrationRecorder::Kind::kMvc,
                   c.value(), p.pipeline.processing.sample_rate_hz, p.pipeline.calibration);
    pending = c;
    ctx.log().info("recording {} for {} s", c.kind() == msg::COMMAND_EMG_CALIBRATE_REST ? "rest" : "MVC", c.value());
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
    if (pending) status += "; calibrating " + std::to_string(static_cast<int>(100 * recorder.progress())) + "%";
    ctx.set_state(out.stale ? msg::PROCESS_DEGRADED : msg::PROCESS_RUNNING, status);
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("intent-estimator", argc, argv, avf::run);
}
