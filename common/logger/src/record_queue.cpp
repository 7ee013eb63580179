#include "avf/logger/record_queue.hpp"

namespace avf::logger {

RecordQueue::RecordQueue(std::size_t capacity, std::size_t tables, std::size_t notify_rows)
    : capacity_(capacity), notify_rows_(notify_rows == 0 ? 1 : notify_rows),
      overflow_(new std::atomic<std::uint64_t>[tables == 0 ? 1 : tables]) {
  for (std::size_t i = 0; i < (tables == 0 ? 1 : tables); ++i) overflow_[i].store(0);
  rows_.reserve(capacity_);
}

bool RecordQueue::push(Row&& row) {
  std::size_t size;
  {
    std::lock_guard lock(mutex_);
    // A writer event is never dropped (a few per publisher and run): the outage it
    // announces must be recorded even when the samples overflow.
    if (row.kind == RowKind::kSample && rows_.size() >= capacity_) {
      overflow_[row.table].fetch_add(1, std::memory_order_relaxed);
      overflow_total_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    rows_.push_back(std::move(row));
    size = rows_.size();
  }
  pushed_.fetch_add(1, std::memory_order_relaxed);
  if (size > high_water_.load(std::memory_order_relaxed)) high_water_.store(size, std::memory_order_relaxed);
  if (size == notify_rows_) cv_.notify_one();
  return true;
}

void RecordQueue::pop_all(std::vector<Row>& out, std::chrono::nanoseconds timeout) {
  out.clear();
  std::unique_lock lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return woken_ || rows_.size() >= notify_rows_; });
  woken_ = false;
  out.swap(rows_);
  // The swapped-in vector keeps the consumer's capacity; reserve once if it had none.
  if (rows_.capacity() < capacity_) rows_.reserve(capacity_);
}

void RecordQueue::wake() {
  {
    std::lock_guard lock(mutex_);
    woken_ = true;
  }
  cv_.notify_one();
}

}  // namespace avf::logger
