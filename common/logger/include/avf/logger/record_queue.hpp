// The hand-off between the DDS listener threads and the writer thread: a bounded
// multi-producer queue of Rows with a short critical section (a move into a vector whose
// capacity is reserved once). A full queue drops the row and counts it per table: loss
// is never silent (SessionLogger records the count as an "overflow" event and the
// sequence gap it leaves).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "avf/logger/schema.hpp"

namespace avf::logger {

class RecordQueue {
 public:
  // capacity: rows held at most; tables: number of tables (overflow counters);
  // notify_rows: a push that brings the queue to this many rows wakes the consumer early.
  RecordQueue(std::size_t capacity, std::size_t tables, std::size_t notify_rows);

  // Any thread. Never blocks beyond the queue's short lock. false: the queue was full,
  // the row is dropped and counted. A writer event (RowKind other than kSample) is
  // queued even then (it may grow the queue's storage by its few entries).
  bool push(Row&& row);

  // Consumer: waits up to `timeout` for rows (returns early once notify_rows are queued
  // or wake() is called), then swaps everything queued into `out` (cleared first).
  void pop_all(std::vector<Row>& out, std::chrono::nanoseconds timeout);
  // Wakes a consumer waiting in pop_all.
  void wake();

  std::size_t capacity() const { return capacity_; }
  std::uint64_t overflow(std::size_t table) const { return overflow_[table].load(std::memory_order_relaxed); }
  std::uint64_t overflow_total() const { return overflow_total_.load(std::memory_order_relaxed); }
  std::size_t high_water() const { return high_water_.load(std::memory_order_relaxed); }
  std::uint64_t pushed() const { return pushed_.load(std::memory_order_relaxed); }

 private:
  const std::size_t capacity_;
  const std::size_t notify_rows_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Row> rows_;
  bool woken_ = false;
  std::unique_ptr<std::atomic<std::uint64_t>[]> overflow_;
  std::atomic<std::uint64_t> overflow_total_{0};
  std::atomic<std::size_t> high_water_{0};
  std::atomic<std::uint64_t> pushed_{0};
};

}  // namespace avf::logger
