#include "avf/dds/emg_msg.hpp"

#include "avf/core/periodic_loop.hpp"

namespace avf::dds {

msg::EmgSourceKind source_to_msg(emg::SourceKind kind) {
  switch (kind) {
    case emg::SourceKind::kMyo: return msg::EMG_SOURCE_MYO;
    case emg::SourceKind::kSynthetic: return msg::EMG_SOURCE_SYNTHETIC;
    case emg::SourceKind::kReplay: break;
  }
  return msg::EMG_SOURCE_REPLAY;
}

void frame_to_msg(const emg::EmgFrame& frame, msg::EmgFrame& out) {
  out.seq(frame.seq);
  out.flags(frame.flags);
  out.lost_samples(frame.lost_samples);
  out.samples().resize(frame.count);
  for (std::uint32_t k = 0; k < frame.count; ++k) {
    out.samples()[k].device_time_ns(frame.samples[k].device_time_ns);
    out.samples()[k].sample_index(frame.samples[k].sample_index);
    out.samples()[k].channel(frame.samples[k].channel);
  }
}

emg::EmgSample sample_from_msg(const msg::EmgSample& s) {
  emg::EmgSample sample;
  sample.device_time_ns = s.device_time_ns();
  sample.sample_index = s.sample_index();
  sample.channel = s.channel();
  return sample;
}

void status_to_msg(const emg::EmgBridgeStatus& st, msg::EmgDeviceStatus& out) {
  out.stamp_ns(wall_clock_ns());
  out.device(st.device.substr(0, 63));
  out.connected(st.source.connected);
  out.battery_percent(st.source.battery_percent);
  out.measured_rate_hz(st.source.measured_rate_hz);
  out.samples_received(st.source.samples_received);
  out.samples_lost(st.source.samples_lost);
  out.reconnects(st.source.reconnects);
  out.detail(st.detail.substr(0, 127));
}

emg::ChannelVector drive_from_msg(const msg::MuscleDrive& m) {
  emg::ChannelVector d;
  for (std::size_t i = 0; i < emg::kChannels; ++i) d[static_cast<int>(i)] = m.drive()[i];
  return d;
}

void activation_to_msg(const emg::ActivationOutput& a, msg::Activation& out) {
  out.gamma(a.gamma);
  for (std::size_t i = 0; i < emg::kChannels; ++i) {
    out.mav()[i] = a.mav[static_cast<int>(i)];
    out.mav_normalised()[i] = a.mav_normalised[static_cast<int>(i)];
  }
  out.clutch_open(a.clutch_open);
  out.calibrated(a.calibrated);
  out.stale(a.stale);
  out.bad_channels(a.bad_channels);
  out.processing_delay_s(a.processing_delay_s);
}

void calibration_to_msg(const emg::Calibration& c, msg::Calibration& out) {
  out.stamp_ns(c.stamp_ns);
  out.subject(c.subject.substr(0, 63));
  out.valid(true);
  for (std::size_t i = 0; i < emg::kChannels; ++i) {
    out.rest()[i] = c.rest[static_cast<int>(i)];
    out.mvc()[i] = c.mvc[static_cast<int>(i)];
  }
}

}  // namespace avf::dds
