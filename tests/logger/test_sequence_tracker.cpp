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

}  // namespace
}  // namespace avf::logger
