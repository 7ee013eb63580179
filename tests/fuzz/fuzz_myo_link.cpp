// libFuzzer target: MyoLink::feed, the bytes myo-bridge reads from the BLED112's serial
// port (common/emg/myo_link.hpp), with the link's clock, ticks and drains around it as
// myo-bridge drives them.
//
// Input: records [dt_ms: u8][n: u8][n bytes]; each record is one read of the port that
// arrives dt_ms after the previous one (n = 0: only time passes). A truncated last record
// is fed as far as it goes. The seeds (corpus/myo_link/) are a whole session recorded
// against a scripted dongle (make_myo_link_seed.cpp): reset, scan, connect, configure,
// stream, disconnect.
//
// Properties checked beyond the sanitizers: every frame holds 1..kMaxFrameSamples
// samples; sample indexes strictly increase and device times never go back
// (myo_link.hpp: "times stay monotonic"); every packet the link writes is a whole BGAPI
// command; the counters of status() agree with the frames delivered.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "avf/emg/bgapi.hpp"
#include "avf/emg/myo_link.hpp"
#include "fuzz_util.hpp"

namespace {

using avf::emg::EmgFrame;
using avf::emg::myo::MyoLink;

constexpr std::int64_t kMs = 1'000'000;

struct Run {
  MyoLink link;
  EmgFrame frame;
  bool have_sample = false;
  std::uint64_t last_index = 0;
  std::int64_t last_time = 0;
  std::uint64_t samples = 0;

  void drain(std::int64_t now) {
    avf::emg::bgapi::Bytes tx;
    while (link.pop_tx(tx)) {
      AVF_FUZZ_CHECK(tx.size >= avf::emg::bgapi::kHeaderSize && tx.size <= tx.data.size(),
                     "a written packet of " + std::to_string(tx.size) + " bytes");
      // A command the link writes must decode as exactly one packet.
      avf::emg::bgapi::Decoder d;
      avf::emg::bgapi::Packet p;
      std::size_t complete = 0;
      for (std::size_t i = 0; i < tx.size; ++i) complete += d.push(tx.data[i], p) ? 1 : 0;
      AVF_FUZZ_CHECK(complete == 1 && !p.event, "a written packet that is not one command");
    }
    while (link.poll(now, frame)) {
      AVF_FUZZ_CHECK(frame.count >= 1 && frame.count <= avf::emg::kMaxFrameSamples,
                     "a frame of " + std::to_string(frame.count) + " samples");
      for (std::uint32_t i = 0; i < frame.count; ++i) {
        const auto& s = frame.samples[i];
        if (have_sample) {
          AVF_FUZZ_CHECK(s.sample_index > last_index,
                         "sample index " + std::to_string(s.sample_index) + " after " +
                             std::to_string(last_index));
          AVF_FUZZ_CHECK(s.device_time_ns >= last_time,
                         "device time " + std::to_string(s.device_time_ns) + " ns after " +
                             std::to_string(last_time) + " ns");
        }
        have_sample = true;
        last_index = s.sample_index;
        last_time = s.device_time_ns;
        ++samples;
      }
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto run = std::make_unique<Run>();  // frames and rings: ~30 KB, off the stack
  run->link.configure(avf::emg::myo::MyoLinkParams{});
  std::int64_t now = 0;
  run->link.start(now);
  run->drain(now);
  const std::span<const std::uint8_t> in(data, size);
  std::size_t at = 0;
  while (at + 2 <= in.size()) {
    now += static_cast<std::int64_t>(in[at]) * kMs;
    const std::size_t n = std::min<std::size_t>(in[at + 1], in.size() - at - 2);
    run->link.feed(in.subspan(at + 2, n), now);
    run->drain(now);
    run->link.tick(now);
    run->drain(now);
    at += 2 + n;
  }
  // Long silence at the end: the timeouts and the backoff run.
  for (int k = 0; k < 4; ++k) {
    now += 3000 * kMs;
    run->link.tick(now);
    run->drain(now);
  }
  const auto status = run->link.status();
  // Two samples per EMG packet; frames dropped by a full queue were never delivered.
  AVF_FUZZ_CHECK(status.samples_received == run->samples + 2 * run->link.frames_overflowed(),
                 "status counts " + std::to_string(status.samples_received) + " samples, " +
                     std::to_string(run->samples) + " were delivered");
  AVF_FUZZ_CHECK(avf::emg::myo::to_string(run->link.state()) != nullptr, "a state without a name");
  return 0;
}
