#include "avf/emg/offline.hpp"

#include "avf/core/csv.hpp"

namespace avf::emg {

void EmgPipelineParams::declare(config::Section& s) {
  s.section("processing", "EMG signal chain", [this](config::Section& p) { processing.declare(p); });
  s.section("calibration", "rest/MVC calibration", [this](config::Section& c) { calibration.declare(c); });
}

ChannelMask EmgPipelineParams::gamma_channels() const {
  ChannelMask m = 0;
  for (std::size_t c = 0; c < kChannels; ++c) {
    if (processing.channel_weights[c] > 0) m |= 1u << c;
  }
  return m;
}

EmgPipelineParams load_pipeline_params(const std::filesystem::path& cfg) {
  const nlohmann::json root = config::read_json_file(cfg);
  // The service's whole file works as well as its "intent" section alone.
  const bool service_file = root.is_object() && root.contains("intent") && root["intent"].is_object();
  const nlohmann::json& node = service_file ? root["intent"] : root;
  EmgPipelineParams p;
  config::bind_or_throw(node, cfg.parent_path(), cfg.string(),
                        [&p](config::Section& s) { p.declare(s); });
  auto issues = p.processing.validate();
  if (!issues.empty()) throw config::ConfigError(cfg.string(), std::move(issues));
  return p;
}

std::vector<ActivationOutput> process_recording(const EmgRecording& rec, EmgProcessor& processor) {
  std::vector<ActivationOutput> out(rec.samples.size());
  ActivationOutput a;
  for (std::size_t i = 0; i < rec.samples.size(); ++i) {
    // Offline the host clock is the device clock: a recording is never stale.
    processor.update(rec.samples[i], rec.samples[i].device_time_ns, a);
    out[i] = a;
  }
  return out;
}

std::vector<std::string> output_columns() {
  std::vector<std::string> cols = {"t", "seq"};
  for (std::size_t c = 0; c < kChannels; ++c) cols.push_back("mav" + std::to_string(c));
  for (const char* n : {"gamma", "clutch_open", "calibrated", "stale", "warmed_up", "bad_channels"}) {
    cols.emplace_back(n);
  }
  return cols;
}

std::vector<double> output_row(const ActivationOutput& a) {
  std::vector<double> row;
  row.reserve(2 + kChannels + 6);
  row.push_back(static_cast<double>(a.device_time_ns) * 1e-9);
  row.push_back(static_cast<double>(a.sample_index));
  for (int c = 0; c < static_cast<int>(kChannels); ++c) row.push_back(a.mav[c]);
  row.push_back(a.gamma);
  row.push_back(a.clutch_open ? 1 : 0);
  row.push_back(a.calibrated ? 1 : 0);
  row.push_back(a.stale ? 1 : 0);
  row.push_back(a.warmed_up ? 1 : 0);
  row.push_back(static_cast<double>(a.bad_channels));
  return row;
}

OfflineSummary process_emg_csv(const std::filesystem::path& in, const std::filesystem::path& cfg,
                               const std::filesystem::path& out) {
  const EmgPipelineParams p = load_pipeline_params(cfg);
  EmgRecording rec = read_emg_csv(in, p.processing.sample_rate_hz);
  EmgProcessor processor;
  processor.configure(p.processing);
  if (!p.calibration.file.empty()) {
    processor.set_calibration(load_calibration(p.calibration.file,
                                               p.calibration.criteria(p.gamma_channels())),
                              p.calibration.criteria(p.gamma_channels()));
  }
  const auto outputs = process_recording(rec, processor);
  std::vector<std::vector<double>> rows;
  rows.reserve(outputs.size());
  OfflineSummary sum;
  std::size_t open = 0;
  for (const auto& a : outputs) {
    rows.push_back(output_row(a));
    open += a.clutch_open ? 1 : 0;
  }
  csv::write(out, output_columns(), rows);
  sum.samples = outputs.size();
  sum.calibrated = processor.calibrated();
  sum.clutch_transitions = outputs.empty() ? 0 : outputs.back().clutch_transitions;
  sum.clutch_open_fraction = outputs.empty() ? 0 : static_cast<double>(open) / static_cast<double>(outputs.size());
  sum.processing_delay_s = p.processing.processing_delay_s();
  sum.input_format = rec.format;
  return sum;
}

}  // namespace avf::emg
