// Received versus expected samples from sequence numbers (sequence_tracker.hpp).
#include <gtest/gtest.h>

#include "avf/logger/sequence_tracker.hpp"
#include "logger_test_util.hpp"

namespace avf::logger {
namespace {

using namespace test;

TEST(SequenceTracker, GapsOutOfOrderAndRestart) {
  SequenceTracker t(2);
  EXPECT_FALSE(t.observe(0, 1, 10).gap);  // joins late: no gap
  EXPECT_FALSE(t.observe(0, 1, 11).gap);
  auto g = t.observe(0, 1, 15).gap;
  ASSERT_TRUE(g);
  EXPECT_EQ(g->from_seq, 12u);
  EXPECT_EQ(g->to_seq, 14u);
  EXPECT_EQ(g->count, 3u);
  EXPECT_EQ(g->reason, GapReason::kSequence);
  EXPECT_FALSE(t.observe(0, 1, 13).gap);  // late: out of order, not a gap
  EXPECT_FALSE(t.observe(0, 2, 0).gap);   // another writer on the same topic: its own stream
  EXPECT_EQ(t.counts(0).received, 5u);
  EXPECT_EQ(t.counts(0).missing, 3u);
  EXPECT_EQ(t.counts(0).out_of_order, 1u);
  EXPECT_EQ(t.counts(0).expected(), 7u);  // 10, 11, 12..14, 15 and writer 2's 0
  t.restore(1, 9, 100);
  EXPECT_TRUE(t.observe(1, 9, 99).duplicate);  // re-sent history, already in the database
  EXPECT_TRUE(t.observe(1, 9, 100).duplicate);
  EXPECT_EQ(t.counts(1).duplicates, 2u);
  EXPECT_EQ(t.counts(1).received, 0u);
  g = t.observe(1, 9, 150).gap;
  ASSERT_TRUE(g);
  EXPECT_EQ(g->reason, GapReason::kRestart);
  EXPECT_EQ(g->count, 49u);
  EXPECT_TRUE(t.observe(1, 9, 80).duplicate);
  g = t.observe(1, 9, 152).gap;
  ASSERT_TRUE(g);
  EXPECT_EQ(g->reason, GapReason::kSequence);
}

constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint32_t kTrial = 1;  // the outages below happen during trial 1

// Samples seq from..to of `writer` on table 0, one every `step_ms` from `t0_ms`.
void feed(SequenceTracker& t, std::uint64_t writer, std::uint64_t from, std::uint64_t to, std::int64_t t0_ms,
          double step_ms) {
  for (std::uint64_t k = from; k <= to; ++k) {
    const auto recv = static_cast<std::int64_t>((static_cast<double>(t0_ms) + step_ms * static_cast<double>(k - from)) * 1e6);
    ASSERT_FALSE(t.observe(0, writer, k, recv, 0, kTrial).gap) << "seq " << k;
  }
}

// A restarted fixture-controller: its FixtureCommand seq is the driver's tick, so the new
// writer continues the numbering and the outage is counted exactly. Its old writer is
// lost only when its participant's lease runs out, after the new one took over.
TEST(SequenceTracker, APublisherRestartedBeforeItsLeaseRanOutIsAWriterLostGapBySeq) {
  SequenceTracker t(1);
  feed(t, 1, 0, 999, 0, 1.0);  // last sample at 999 ms
  // The restarted publisher's first command answers tick 2500, at 2.5 s.
  EXPECT_FALSE(t.observe(0, 2, 2500, 2500 * kMs, 0, kTrial).gap);  // nothing known lost yet
  feed(t, 2, 2501, 2600, 2501, 1.0);
  const auto g = t.writer_lost(0, 1, 4000 * kMs, kTrial);  // the old writer's lease (3 s) ran out
  ASSERT_TRUE(g);
  EXPECT_EQ(g->reason, GapReason::kWriterLost);
  EXPECT_STREQ(to_string(g->reason), "writer_lost");
  EXPECT_EQ(g->writer, 1u);
  EXPECT_EQ(g->from_seq, 1000u);
  EXPECT_EQ(g->to_seq, 2499u);
  EXPECT_EQ(g->count, 1500u);
  EXPECT_FALSE(g->estimated);
  EXPECT_NE(g->detail.find("writer lost after seq 999"), std::string::npos) << g->detail;
  EXPECT_NE(g->detail.find("1500 missing by seq"), std::string::npos) << g->detail;
  EXPECT_EQ(t.counts(0).missing, 1500u);
  EXPECT_EQ(t.counts(0).gaps, 1u);
  EXPECT_EQ(t.counts(0).writers_lost, 1u);
  EXPECT_EQ(t.counts(0).writer_lost_missing, 1500u);
  EXPECT_EQ(t.counts(0).expected(), 1000u + 101u + 1500u);  // 0..2600
  EXPECT_FALSE(t.writer_lost(0, 1, 4001 * kMs, kTrial));  // once
  EXPECT_EQ(t.counts(0).writers_lost, 1u);
}

// The other order: the lease ran out first (a slow restart), the new writer comes later.
TEST(SequenceTracker, AWriterLostBeforeItsSuccessorCameIsAGapAtTheSuccessorsFirstSample) {
  SequenceTracker t(1);
  feed(t, 1, 0, 999, 0, 1.0);
  EXPECT_FALSE(t.writer_lost(0, 1, 3999 * kMs, kTrial));
  const auto g = t.observe(0, 2, 5000, 5000 * kMs, 0, kTrial).gap;
  ASSERT_TRUE(g);
  EXPECT_EQ(g->reason, GapReason::kWriterLost);
  EXPECT_EQ(g->from_seq, 1000u);
  EXPECT_EQ(g->to_seq, 4999u);
  EXPECT_EQ(g->count, 4000u);
  // A third writer later takes over from nobody: the outage is recorded once.
  EXPECT_FALSE(t.observe(0, 3, 9000, 9000 * kMs, 0, kTrial).gap);
  EXPECT_EQ(t.counts(0).gaps, 1u);
}

// intent-estimator / myo-bridge: a restarted publisher counts from 0 again, so the seqs
// say nothing about the outage; the lost writer's own rate over the silence does.
TEST(SequenceTracker, APerPublisherCounterStartingAgainIsEstimatedFromTheLostWritersRate) {
  SequenceTracker t(1);
  feed(t, 1, 0, 199, 0, 5.0);  // 200 Hz, last sample at 995 ms
  EXPECT_FALSE(t.writer_lost(0, 1, 4000 * kMs, kTrial));
  const auto g = t.observe(0, 2, 0, (995 + 1500) * kMs, 0, kTrial).gap;  // 1.5 s of silence
  ASSERT_TRUE(g);
  EXPECT_EQ(g->reason, GapReason::kWriterLost);
  EXPECT_TRUE(g->estimated);
  EXPECT_EQ(g->count, 299u);  // 300 periods, the slots strictly between the two samples
  EXPECT_EQ(g->from_seq, 200u);
  EXPECT_EQ(g->to_seq, 498u);  // in the lost writer's numbering
  EXPECT_NE(g->detail.find("started its seq again at 0"), std::string::npos) << g->detail;
  EXPECT_NE(g->detail.find("estimated from the lost writer's 200.0 Hz"), std::string::npos) << g->detail;
  // The new writer's own stream goes on as any other.
  EXPECT_FALSE(t.observe(0, 2, 1, 2500 * kMs, 0, kTrial).gap);
  const auto j = t.observe(0, 2, 5, 2520 * kMs, 0, kTrial).gap;
  ASSERT_TRUE(j);
  EXPECT_EQ(j->reason, GapReason::kSequence);
  EXPECT_NE(j->detail.find("sequence jump"), std::string::npos) << j->detail;
}

// A writer running beside the lost one (two pedal sources) did not take over from it,
// and a take-over without a missing sample is no gap.
TEST(SequenceTracker, OnlyAWriterStartingAfterTheLostOnesLastSampleTakesOver) {
  SequenceTracker t(1);
  feed(t, 1, 0, 99, 0, 1.0);
  EXPECT_FALSE(t.observe(0, 7, 0, 50 * kMs, 0, kTrial).gap);  // another publisher, from 50 ms on
  EXPECT_FALSE(t.observe(0, 7, 1, 150 * kMs, 0, kTrial).gap);
  EXPECT_FALSE(t.writer_lost(0, 1, 200 * kMs, kTrial));  // writer 7 began before writer 1's last sample
  EXPECT_FALSE(t.observe(0, 8, 100, 300 * kMs, 0, kTrial).gap);  // continues at last + 1: nothing missing
  EXPECT_EQ(t.counts(0).gaps, 0u);
  EXPECT_EQ(t.counts(0).writers_lost, 1u);
  EXPECT_FALSE(t.writer_lost(0, 99, 300 * kMs, kTrial));  // a writer that never sent a sample
  EXPECT_EQ(t.counts(0).writers_lost, 1u);
}

// A publisher lost during a trial and never back: its outage up to the trial stop,
// estimated; one lost before the trial is not the trial's (it stays open).
TEST(SequenceTracker, AnOutageNobodyEndedIsClosedAtTheStopOfTheTrialItBeganIn) {
  SequenceTracker t(2);
  feed(t, 1, 0, 999, 0, 1.0);  // 1 kHz until 999 ms
  for (std::uint64_t k = 0; k < 10; ++k) t.observe(1, 5, k, static_cast<std::int64_t>(k) * 100 * kMs, 0, kTrial);
  EXPECT_FALSE(t.writer_lost(1, 5, 1000 * kMs, kTrial));  // lost before the trial (starts at 1.5 s)
  EXPECT_FALSE(t.writer_lost(0, 1, 2000 * kMs, kTrial));  // lost in it
  const auto closed = t.close_outages(3000 * kMs, "the trial stop", 1500 * kMs);
  ASSERT_EQ(closed.size(), 1u);
  EXPECT_EQ(closed[0].table, 0u);
  EXPECT_EQ(closed[0].reason, GapReason::kWriterLost);
  EXPECT_TRUE(closed[0].estimated);
  EXPECT_EQ(closed[0].from_seq, 1000u);
  EXPECT_EQ(closed[0].count, 2001u);  // 1 kHz from 999 ms to 3000 ms
  EXPECT_NE(closed[0].detail.find("no writer took over within 2.001 s (the trial stop)"), std::string::npos)
      << closed[0].detail;
  EXPECT_TRUE(t.close_outages(4000 * kMs, "the trial stop", 1500 * kMs).empty());  // closed once
  EXPECT_FALSE(t.observe(0, 2, 5000, 5000 * kMs, 0, kTrial).gap);  // a writer later reveals no second gap
}

// The logger's own restart: the gap says when this stream's first sample came and when
// its writer matched, which is where one stream loses more than another.
TEST(SequenceTracker, TheRestartGapSaysWhenTheStreamCameBack) {
  SequenceTracker t(1);
  t.restore(0, 3, 100, 10'000 * kMs);
  t.writer_matched(0, 3, 10'800 * kMs);
  const auto g = t.observe(0, 3, 1301, 11'000 * kMs, 0, kTrial).gap;
  ASSERT_TRUE(g);
  EXPECT_EQ(g->reason, GapReason::kRestart);
  EXPECT_EQ(g->count, 1200u);
  EXPECT_NE(g->detail.find("received 1.000 s after the logger resumed (its writer matched after 0.800 s)"),
            std::string::npos)
      << g->detail;
}

// A new writer's first samples can arrive bunched (discovered late, its history re-sent at
// once): reception times would overstate its rate. The stamps (the publisher's clock) do
// not.
TEST(SequenceTracker, TheRateOfALostWriterComesFromItsStampsWhereItHasThem) {
  SequenceTracker t(1);
  const std::int64_t t0 = 1'000'000 * kMs;
  for (std::uint64_t k = 0; k < 100; ++k) {
    const std::int64_t stamp = t0 + static_cast<std::int64_t>(k) * 10 * kMs;  // 100 Hz
    const std::int64_t recv = k < 50 ? t0 + 500 * kMs : stamp + 10 * kMs;     // the first half at once
    ASSERT_FALSE(t.observe(0, 1, k, recv, stamp, kTrial).gap);
  }
  EXPECT_FALSE(t.writer_lost(0, 1, t0 + 4000 * kMs, kTrial));
  const auto g = t.observe(0, 2, 0, t0 + 2000 * kMs, t0 + 990 * kMs + 1000 * kMs, kTrial).gap;  // 1 s after the last stamp
  ASSERT_TRUE(g);
  EXPECT_TRUE(g->estimated);
  EXPECT_EQ(g->count, 99u);
  EXPECT_NE(g->detail.find("100.0 Hz (by its stamps)"), std::string::npos) << g->detail;
  // Stamps that do not run forward (a publisher whose clock started again): reception times.
  SequenceTracker u(1);
  for (std::uint64_t k = 0; k < 100; ++k) u.observe(0, 1, k, t0 + static_cast<std::int64_t>(k) * 10 * kMs, 5 + static_cast<std::int64_t>(k), kTrial);
  u.writer_lost(0, 1, t0 + 3000 * kMs, kTrial);
  const auto h = u.observe(0, 2, 0, t0 + 990 * kMs + 1000 * kMs, 1, kTrial).gap;
  ASSERT_TRUE(h);
  EXPECT_EQ(h->count, 99u);
  EXPECT_NE(h->detail.find("(by reception times)"), std::string::npos) << h->detail;
}

// A publisher stopped after one trial missed nothing the study records: no gap (its
// events remain), even if its successor is heard first in the next trial (it joined that
// trial late). The same during a trial is a gap, of the trial it began in.
TEST(SequenceTracker, AnOutageThatBeganBetweenTrialsIsNoGap) {
  SequenceTracker t(1);
  for (std::uint64_t k = 0; k < 100; ++k) t.observe(0, 1, k, static_cast<std::int64_t>(k) * kMs, 0, 0);
  EXPECT_FALSE(t.writer_lost(0, 1, 200 * kMs, 0));
  EXPECT_FALSE(t.observe(0, 2, 500, 500 * kMs, 0, 2).gap);  // trial 2 began before it was heard
  EXPECT_EQ(t.counts(0).gaps, 0u);
  EXPECT_EQ(t.counts(0).writers_lost, 1u);
  // Lost during trial 3, the new writer's first sample after it: trial 3's outage.
  for (std::uint64_t k = 501; k < 600; ++k) t.observe(0, 2, k, static_cast<std::int64_t>(k) * kMs, 0, 3);
  EXPECT_FALSE(t.writer_lost(0, 2, 700 * kMs, 3));
  const auto g = t.observe(0, 3, 900, 900 * kMs, 0, 0).gap;
  ASSERT_TRUE(g);
  EXPECT_EQ(g->trial, 3u);
  EXPECT_EQ(g->count, 300u);
}

// robot-driver restarted (issue 15, fault matrix, real time, "SIGKILL robot-driver"): the
// tick that FixtureCommand's and FixtureState's seq follow starts again at 0 while their
// publisher, fixture-controller, lives on as the same writer. The new numbering is a new
// stream whose losses count by seq, not a run of samples "out of order".
TEST(SequenceTracker, ASeqStartingAgainFromTheSameWriterIsANewStreamWithItsOwnGaps) {
  SequenceTracker t(1);
  feed(t, 1, 30'000, 31'999, 0, 1.0);  // last sample at 1999 ms
  // The driver is down for 0.7 s; its new tick starts at 0, the controller answers from tick 3.
  const auto o = t.observe(0, 1, 3, 2700 * kMs, 0, kTrial);
  EXPECT_FALSE(o.gap);
  ASSERT_TRUE(o.seq_restart);
  EXPECT_EQ(o.seq_restart->last_seq, 31'999u);
  EXPECT_EQ(o.seq_restart->first_seq, 3u);
  EXPECT_EQ(o.seq_restart->silent_ns, 701 * kMs);
  EXPECT_NE(o.seq_restart->detail.find("seq went back from 31999 to 3 on the same writer, 0.701 s after"),
            std::string::npos)
      << o.seq_restart->detail;
  EXPECT_EQ(t.counts(0).seq_restarts, 1u);
  feed(t, 1, 4, 100, 2701, 1.0);
  const auto g = t.observe(0, 1, 105, 2802 * kMs, 0, kTrial).gap;  // 101..104 lost in transit
  ASSERT_TRUE(g);
  EXPECT_EQ(g->reason, GapReason::kSequence);
  EXPECT_EQ(g->from_seq, 101u);
  EXPECT_EQ(g->count, 4u);
  EXPECT_EQ(t.counts(0).out_of_order, 0u);
  EXPECT_EQ(t.counts(0).missing, 4u);
  // A late sample close below the newest is still out of order, not a new numbering.
  EXPECT_FALSE(t.observe(0, 1, 102, 2803 * kMs, 0, kTrial).gap);
  EXPECT_EQ(t.counts(0).out_of_order, 1u);
  EXPECT_FALSE(t.observe(0, 1, 106, 2804 * kMs, 0, kTrial).gap);
  EXPECT_EQ(t.counts(0).missing, 4u);
  EXPECT_EQ(t.counts(0).seq_restarts, 1u);
  EXPECT_EQ(t.take_dirty().back().last_seq, 106u);  // seq_state follows the new numbering
}

// The same while the logger was down: far below the restored seq is not re-sent history
// (a duplicate) but a new numbering; the history within the window still is.
TEST(SequenceTracker, ANewNumberingWhileTheLoggerWasDownIsNotADuplicate) {
  SequenceTracker t(1);
  t.restore(0, 4, 50'000, 10'000 * kMs);
  EXPECT_TRUE(t.observe(0, 4, 49'500, 10'100 * kMs, 0, kTrial).duplicate);
  const auto o = t.observe(0, 4, 12, 10'200 * kMs, 0, kTrial);
  EXPECT_FALSE(o.duplicate);
  EXPECT_FALSE(o.gap);
  ASSERT_TRUE(o.seq_restart);
  EXPECT_NE(o.seq_restart->detail.find("while the logger was down"), std::string::npos) << o.seq_restart->detail;
  EXPECT_FALSE(t.observe(0, 4, 13, 10'201 * kMs, 0, kTrial).duplicate);
  const auto g = t.observe(0, 4, 20, 10'202 * kMs, 0, kTrial).gap;
  ASSERT_TRUE(g);
  EXPECT_EQ(g->reason, GapReason::kSequence);
  EXPECT_EQ(g->count, 6u);
  EXPECT_EQ(t.counts(0).received, 3u);
  EXPECT_EQ(t.counts(0).duplicates, 1u);
}

// sim-operator's pedal (issue 15, fault matrix, lockstep, "SIGKILL sim-operator": an
// estimate of 51 190 810 457 samples): its pedals carry the driver's stamp (simulated time
// from 0) except the keep-alive ones, stamped with the wall clock, and the restarted
// publisher's first pedal is such a keep-alive. Stamps of two clocks say nothing about the
// silence: the estimate then comes from the reception times.
TEST(SequenceTracker, StampsOfAnotherClockDoNotMakeTheEstimate) {
  constexpr std::int64_t kWall = 1'781'000'000'000'000'000;  // a wall clock in 2026 [ns]
  constexpr std::int64_t kSim = 10'000'000'000;              // simulated time 10 s
  SequenceTracker t(1);
  for (std::uint64_t k = 0; k < 100; ++k) {  // 20 Hz, stamped in simulated time
    const auto step = static_cast<std::int64_t>(k) * 50 * kMs;
    ASSERT_FALSE(t.observe(0, 1, k, kWall + step, kSim + step, kTrial).gap);
  }
  EXPECT_FALSE(t.writer_lost(0, 1, kWall + 8000 * kMs, kTrial));
  // 6 s of silence; the new writer's first sample stamped with the wall clock.
  const std::int64_t first = kWall + 4950 * kMs + 6000 * kMs;
  const auto g = t.observe(0, 2, 0, first, first, kTrial).gap;
  ASSERT_TRUE(g);
  EXPECT_TRUE(g->estimated);
  EXPECT_EQ(g->count, 119u) << g->detail;  // 20 Hz over 6 s of reception times
  EXPECT_NE(g->detail.find("20.0 Hz (by reception times: the stamps are not of one clock)"), std::string::npos)
      << g->detail;
  // A lost writer whose own stamps switched clock (its last one a keep-alive on the wall
  // clock): its rate by those stamps would be ~0 and hide the outage.
  SequenceTracker u(1);
  for (std::uint64_t k = 0; k < 100; ++k) {
    const auto step = static_cast<std::int64_t>(k) * 50 * kMs;
    u.observe(0, 1, k, kWall + step, k == 99 ? kWall + step : kSim + step, kTrial);
  }
  u.writer_lost(0, 1, kWall + 8000 * kMs, kTrial);
  const auto h = u.observe(0, 2, 0, first, first + 1, kTrial).gap;
  ASSERT_TRUE(h);
  EXPECT_EQ(h->count, 119u) << h->detail;
}

}  // namespace
}  // namespace avf::logger
