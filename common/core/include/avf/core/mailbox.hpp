// One-slot mailbox from a middleware callback to a real-time thread that must wait for a
// value with a deadline and never block on a lock the producer holds (no priority
// inversion: the control thread runs SCHED_FIFO in the lab, the DDS listener does not).
//
// Storage is a sequence lock over std::atomic words (race-free in the C++ memory model:
// the payload is copied word by word, the writer's stores released after its odd
// sequence store and the reader's loads acquired before it checks the sequence again).
// The waiting side sleeps on a Linux futex with an absolute CLOCK_MONOTONIC deadline
// (FUTEX_WAIT_BITSET), woken by every put().
//
// The reader never spins without bound: a writer pre-empted between its two sequence
// stores (a SCHED_FIFO reader on the writer's CPU keeps it from ever finishing) would
// otherwise livelock the reader. read() retries a fixed, small number of times
// (kReadAttempts, well under a microsecond) and then hands back the last value it read
// consistently, saying so (MailboxRead::kKeptLast). It never returns a torn value.
//
// One producer thread and one consumer thread at a time (a DDS reader's listener is
// serialised; the consumer is the control thread): the consumer's last consistent copy
// lives here, on the reader's side. T must be trivially copyable. Nothing here allocates.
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

// What Mailbox::read_newest() put into its `out`.
enum class MailboxRead : std::uint8_t {
  kEmpty,     // nothing yet: no put() had completed when this consumer first read; `out` untouched
  kNewest,    // the newest completely written value
  kKeptLast,  // a put() was mid-copy on every attempt: this consumer's last consistent value
};

template <class T>
class Mailbox {
  static_assert(std::is_trivially_copyable_v<T>, "Mailbox<T> needs a trivially copyable T");
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

 public:
  // Attempts of one read before it falls back to the last consistent value. A put() on
  // another CPU copies a few words in tens of nanoseconds; a CPU pause between attempts
  // gives it the time, and the whole read stays under a microsecond.
  static constexpr int kReadAttempts = 16;

  // Producer: publishes `value` and wakes every waiter.
  void put(const T& value) {
    std::uint64_t words[kWords] = {};
    std::memcpy(words, &value, sizeof(T));
    const std::uint32_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: write in progress
    // Release per word: a reader that sees any new word also sees the odd sequence
    // above, so its second sequence check fails (no stand-alone fence: ThreadSanitizer
    // does not model those).
    for (std::size_t i = 0; i < kWords; ++i) data_[i].store(words[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
    events_.fetch_add(1, std::memory_order_release);
    futex(&events_, FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr);
  }

  // Consumer: copies the newest value into `out`, or, when a put() stays mid-copy
  // through kReadAttempts attempts, this consumer's last consistent value. Never blocks,
  // never spins past kReadAttempts, never writes a torn value into `out`.
  MailboxRead read_newest(T& out) const {
    std::uint64_t words[kWords];
    for (int attempt = 0; attempt < kReadAttempts; ++attempt) {
      if (attempt > 0) cpu_pause();
      const std::uint32_t s0 = seq_.load(std::memory_order_acquire);
      if (s0 == 0) return MailboxRead::kEmpty;  // never written (put() makes it odd first)
      if (s0 & 1u) continue;                     // a put() is copying
      for (std::size_t i = 0; i < kWords; ++i) words[i] = data_[i].load(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) != s0) continue;  // overwritten while copying
      std::memcpy(last_words_, words, sizeof(words));
      has_last_ = true;
      std::memcpy(&out, words, sizeof(T));
      return MailboxRead::kNewest;
    }
    kept_last_reads_.fetch_add(1, std::memory_order_relaxed);
    if (!has_last_) return MailboxRead::kEmpty;
    std::memcpy(&out, last_words_, sizeof(T));
    return MailboxRead::kKeptLast;
  }

  // read_newest() for callers that only need to know whether `out` holds a value
  // (the newest, or the kept last one): false while nothing consistent was ever read.
  bool read(T& out) const { return read_newest(out) != MailboxRead::kEmpty; }

  // Reads that fell back to the kept value (or found none): a writer was pre-empted
  // mid-copy. Any thread may read it.
  std::uint64_t kept_last_reads() const { return kept_last_reads_.load(std::memory_order_relaxed); }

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
  // tests/core/test_mailbox.cpp holds the sequence odd, as a writer pre-empted mid-copy.
  friend struct MailboxTestPeer;

  static void cpu_pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    asm volatile("yield");
#endif
  }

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
  // The consumer's side: its last consistent copy (touched by the consumer thread only).
  mutable std::uint64_t last_words_[kWords] = {};
  mutable bool has_last_ = false;
  mutable std::atomic<std::uint64_t> kept_last_reads_{0};
};

}  // namespace avf
