// The bounded row queue between the DDS listeners and the writer thread (record_queue.hpp).
#include <gtest/gtest.h>

#include <thread>

#include "avf/logger/record_queue.hpp"
#include "logger_test_util.hpp"

namespace avf::logger {
namespace {

using namespace test;

TEST(RecordQueue, BoundedAndOverflowCounted) {
  RecordQueue q(1000, 2, 100);
  int accepted = 0;
  for (int i = 0; i < 1500; ++i) accepted += q.push(Row{static_cast<std::uint32_t>(i % 2), 0, 0, 0, {}});
  EXPECT_EQ(accepted, 1000);
  EXPECT_EQ(q.overflow_total(), 500u);
  EXPECT_EQ(q.overflow(0) + q.overflow(1), 500u);
  EXPECT_EQ(q.high_water(), 1000u);
  std::vector<Row> out;
  q.pop_all(out, std::chrono::milliseconds(0));
  EXPECT_EQ(out.size(), 1000u);
  q.pop_all(out, std::chrono::milliseconds(0));
  EXPECT_TRUE(out.empty());
}

// A lost writer announced while the queue is full still reaches the writer thread, in
// order behind the samples queued before it (the outage must be recorded).
TEST(RecordQueue, AWriterEventPassesAFullQueueInOrder) {
  RecordQueue q(1000, 1, 100);
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(q.push(Row{0, i, 1, 0, {}}));
  EXPECT_FALSE(q.push(Row{0, 1000, 1, 0, {}}));
  Row lost{0, 1001, 1, 0, {}};
  lost.kind = RowKind::kWriterLost;
  EXPECT_TRUE(q.push(std::move(lost)));
  EXPECT_EQ(q.overflow_total(), 1u);
  std::vector<Row> out;
  q.pop_all(out, std::chrono::milliseconds(0));
  ASSERT_EQ(out.size(), 1001u);
  EXPECT_EQ(out.back().kind, RowKind::kWriterLost);
  EXPECT_EQ(out.front().kind, RowKind::kSample);
}

// Several listener threads and one consumer: every row pushed is either popped or counted
// as overflow, and the rows of each producer come out in the order it pushed them.
TEST(RecordQueue, ManyProducersOneConsumerLoseNothingUncounted) {
  constexpr int kProducers = 4, kRows = 50'000;
  RecordQueue q(5'000, kProducers, 1'000);
  std::atomic<int> done{0};
  std::vector<std::thread> producers;
  for (int p = 0; p < kProducers; ++p) {
    producers.emplace_back([&, p] {
      for (int i = 0; i < kRows; ++i) q.push(Row{static_cast<std::uint32_t>(p), i, 0, 0, {}});
      done.fetch_add(1);
    });
  }
  std::vector<std::int64_t> last(kProducers, -1);
  std::uint64_t popped = 0;
  std::vector<Row> out;
  bool ordered = true;
  while (done.load() < kProducers || !out.empty()) {
    q.pop_all(out, std::chrono::milliseconds(1));
    for (const auto& r : out) {
      ordered &= r.recv_ns > last[r.table];
      last[r.table] = r.recv_ns;
    }
    popped += out.size();
  }
  for (auto& t : producers) t.join();
  q.pop_all(out, std::chrono::milliseconds(0));
  popped += out.size();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(popped + q.overflow_total(), static_cast<std::uint64_t>(kProducers) * kRows);
  std::uint64_t per_table = 0;
  for (int p = 0; p < kProducers; ++p) per_table += q.overflow(static_cast<std::size_t>(p));
  EXPECT_EQ(per_table, q.overflow_total());
  EXPECT_LE(q.high_water(), q.capacity());
}

}  // namespace
}  // namespace avf::logger
