// One-slot mailbox from a middleware callback to a real-time thread that must wait for a
// value with a deadline and never block on a lock the producer holds (no priority
// inversion: the control thread runs SCHED_FIFO in the lab, the DDS listener does not).
//
// Storage is a sequence lock over std::atomic words (race-free in the C++ memory model:
// the payload is copied word by word with relaxed atomics between acquire/release
// operations on the sequence). The waiting side sleeps on a Linux futex with an absolute
// CLOCK_MONOTONIC deadline (FUTEX_WAIT_BITSET), woken by every put().
//
// One producer at a time (a DDS reader's listener is serialised); any number of readers.
// T must be trivially copyable. Nothing here allocates.
#pragma once

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <type_traits>

namespace avf {

template <class T>
class Mailbox {
  static_assert(std::is_trivially_copyable_v<T>, "Mailbox<T> needs a trivially copyable T");
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

 public:
  // Producer: publishes `value` and wakes every waiter.
  void put(const T& value) {
    std::uint64_t words[kWords] = {};
    std::memcpy(words, &value, sizeof(T));
    const std::uint32_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: write in progress
    std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kWords; ++i) data_[i].store(words[i], std::memory_order_relaxed);
    seq_.store(s + 2, std::memory_order_release);
    events_.fetch_add(1, std::memory_order_release);
    futex(&events_, FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr);
  }

  // Copies the newest value; false if nothing was ever put. Never blocks (retries only
  // while a put() is in the middle of its copy, a few dozen nanoseconds).
  bool read(T& out) const {
    std::uint64_t words[kWords];
    for (;;) {
      const std::uint32_t s0 = seq_.load(std::memory_order_acquire);
      if (s0 == 0) return false;
      if (s0 & 1u) continue;
      for (std::size_t i = 0; i < kWords; ++i) words[i] = data_[i].load(std::memory_order_relaxed);
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s0) break;
    }
    std::memcpy(&out, words, sizeof(T));
    return true;
  }

  // Number of put() calls so far (wraps); pass it to wait_change().
  std::uint32_t events() const { return events_.load(std::memory_order_acquire); }

  // Sleeps until put() was called after `seen` was read from events(), or until the
  // absolute CLOCK_MONOTONIC time `deadline_ns`. Returns false on timeout.
  bool wait_change(std::uint32_t seen, std::int64_t deadline_ns) const {
    while (events_.load(std::memory_order_acquire) == seen) {
      timespec ts{};
      ts.tv_sec = deadline_ns / 1'000'000'000;
      ts.tv_nsec = deadline_ns % 1'000'000'000;
      const long r = futex(&events_, FUTEX_WAIT_BITSET_PRIVATE, seen, &ts);
      if (r == -1 && errno == ETIMEDOUT) return events_.load(std::memory_order_acquire) != seen;
    }
    return true;
  }

 private:
  static long futex(const std::atomic<std::uint32_t>* word, int op, std::uint32_t val,
                    const timespec* abs_timeout) {
    // std::atomic<uint32_t> is a plain 32-bit word on Linux (lock-free, same size).
    static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
    auto* addr = const_cast<std::atomic<std::uint32_t>*>(word);
    return syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(addr), op, val, abs_timeout, nullptr,
                   FUTEX_BITSET_MATCH_ANY);
  }

  std::atomic<std::uint32_t> seq_{0};
  mutable std::atomic<std::uint32_t> events_{0};
  std::atomic<std::uint64_t> data_[kWords] = {};
};

}  // namespace avf
