// The per-sample paths of the EMG chain allocate nothing after configure(): the
// processor's update() (both smoothings), the sources' poll() and the Myo link's feed()
// and poll() while streaming. This file includes alloc_counter.hpp, which replaces the
// global operator new (and, without AddressSanitizer, malloc), so it is an executable of
// its own.
#include <gtest/gtest.h>

#include "../support/alloc_counter.hpp"
#include "avf/emg/emg_processor.hpp"
#include "avf/emg/emg_source.hpp"
#include "avf/emg/myo_link.hpp"

namespace avf::emg {
namespace {

using avf::test::AllocationCounter;

TEST(EmgAllocation, ProcessorAndSourcesAllocateNothingPerSample) {
  for (Smoothing sm : {Smoothing::kBoxcar, Smoothing::kExponential}) {
    EmgProcessingParams p;
    p.smoothing = sm;
    EmgProcessor proc;
    proc.configure(p);
    Calibration c;
    c.rest.setConstant(2);
    c.mvc.setConstant(40);
    proc.set_calibration(c);
    SyntheticSource src;
    src.configure(SyntheticParams{});
    src.set_drive(ChannelVector::Constant(0.5));
    EmgRecording rec;
    for (std::uint64_t k = 0; k < 100; ++k) {
      EmgSample s;
      s.sample_index = k;
      s.device_time_ns = static_cast<std::int64_t>(k) * 5'000'000;
      rec.samples.push_back(s);
    }
    ReplaySource replay;
    ReplayParams rp;
    rp.loop = true;
    replay.configure(rec, rp);
    ActivationOutput out;
    EmgFrame f;
    std::int64_t now = 0;
    // Warm-up, then counted.
    for (int i = 0; i < 10; ++i, now += 10'000'000) {
      while (src.poll(now, f)) proc.update(f, now, out);
      while (replay.poll(now, f)) proc.update(f, now, out);
    }
    long allocations = 0;
    {
      AllocationCounter counter;
      for (int i = 0; i < 2000; ++i, now += 10'000'000) {
        while (src.poll(now, f)) proc.update(f, now, out);
        while (replay.poll(now, f)) proc.update(f, now, out);
        proc.update_idle(now, out);
      }
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0) << to_string(sm);
    EXPECT_TRUE(out.warmed_up);
  }
}

TEST(EmgAllocation, MyoLinkStreamingAllocatesNothing) {
  myo::MyoLink link;
  link.configure({});
  link.start(0);
  // Straight to streaming is not possible from outside; drive the sequence quickly.
  std::int64_t now = 0;
  bgapi::Bytes b;
  auto respond = [&](const bgapi::Packet& pk) {
    const auto bytes = bgapi::encode(pk);
    link.feed(bytes.view(), now);
  };
  for (std::uint8_t c = 0; c < 3; ++c) {
    while (link.pop_tx(b)) {}
    const std::uint8_t rsp[] = {c, 0, 0};
    respond(bgapi::response(3, 0, rsp));
  }
  const std::uint8_t ok2[] = {0, 0};
  const std::uint8_t ok3[] = {0, 0, 0};
  respond(bgapi::response(6, 4, ok2));
  respond(bgapi::response(6, 2, ok2));
  bgapi::ScanResponse s;
  const std::uint8_t adv[] = {0x11, 0x06, 0x42, 0x48, 0x12, 0x4a, 0x7f, 0x2c, 0x48, 0x47, 0xb9, 0xde, 0x04,
                              0xa9, 0x01, 0x00, 0x06, 0xd5};
  std::copy(std::begin(adv), std::end(adv), s.adv_data.begin());
  s.data_length = sizeof adv;
  respond(bgapi::scan_response_event(s));
  respond(bgapi::response(6, 4, ok2));
  respond(bgapi::response(6, 3, ok3));
  bgapi::ConnectionStatus cs;
  cs.flags = 1;
  respond(bgapi::connection_status_event(cs));
  for (int i = 0; i < 20 && link.state() != myo::LinkState::kStreaming; ++i) {
    now += 100'000'000;
    link.tick(now);
    respond(bgapi::response(4, 5, ok3));
    respond(bgapi::procedure_completed_event({0, 0, 0x19}));
  }
  ASSERT_EQ(link.state(), myo::LinkState::kStreaming);
  while (link.pop_tx(b)) {}
  std::array<std::uint8_t, 16> v{};
  std::array<bgapi::Bytes, 4> packets;
  for (std::size_t k = 0; k < 4; ++k) packets[k] = bgapi::encode(bgapi::attribute_value_event(0, myo::kEmgHandles[k], 1, v));
  EmgFrame f;
  long allocations = 0;
  std::uint64_t frames = 0;
  {
    AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      now += 10'000'000;
      link.feed(packets[static_cast<std::size_t>(k % 4)].view(), now);
      while (link.poll(now, f)) ++frames;
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(frames, 1000u);
}

}  // namespace
}  // namespace avf::emg
