// Mailbox: the sequence-locked hand-off into the control thread. Values are never torn
// under a concurrent writer; a writer stopped between its two sequence stores (a
// pre-empted DDS listener) never holds the reader: it returns at once with the last
// value it read; wait_change() sleeps to its deadline or wakes on put().
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <future>
#include <thread>

#include "avf/core/mailbox.hpp"
#include "avf/core/periodic_loop.hpp"

namespace avf {

// A put() frozen half-way: the sequence odd and the first half of the new words stored,
// as a writer pre-empted inside put() leaves them.
struct MailboxTestPeer {
  template <class T>
  static void begin_put(Mailbox<T>& box, const T& value) {
    std::uint64_t words[Mailbox<T>::kWords] = {};
    std::memcpy(words, &value, sizeof(T));
    box.seq_.store(box.seq_.load() + 1);
    for (std::size_t i = 0; i < Mailbox<T>::kWords / 2; ++i) box.data_[i].store(words[i]);
  }
  template <class T>
  static void finish_put(Mailbox<T>& box, const T& value) {
    std::uint64_t words[Mailbox<T>::kWords] = {};
    std::memcpy(words, &value, sizeof(T));
    for (std::size_t i = Mailbox<T>::kWords / 2; i < Mailbox<T>::kWords; ++i) box.data_[i].store(words[i]);
    box.seq_.store(box.seq_.load() + 1);
  }
};

namespace {

// Every word carries the same number: a torn copy mixes two numbers. 60 bytes, so the
// last of the eight storage words is partly padding.
struct Stamped {
  std::uint64_t w[7];
  std::uint32_t tail;
  static Stamped of(std::uint64_t n) {
    Stamped s{};
    for (auto& x : s.w) x = n;
    s.tail = static_cast<std::uint32_t>(n);
    return s;
  }
  bool consistent() const {
    for (auto x : w) {
      if (x != w[0]) return false;
    }
    return tail == static_cast<std::uint32_t>(w[0]);
  }
};

TEST(Mailbox, EmptyUntilTheFirstPut) {
  Mailbox<Stamped> box;
  Stamped out = Stamped::of(99);
  EXPECT_FALSE(box.read(out));
  EXPECT_EQ(box.read_newest(out), MailboxRead::kEmpty);
  EXPECT_EQ(out.w[0], 99u);  // untouched
  EXPECT_EQ(box.events(), 0u);
}

TEST(Mailbox, ReadsTheNewestValueAndCountsPuts) {
  Mailbox<Stamped> box;
  box.put(Stamped::of(1));
  box.put(Stamped::of(2));
  Stamped out{};
  ASSERT_EQ(box.read_newest(out), MailboxRead::kNewest);
  EXPECT_TRUE(out.consistent());
  EXPECT_EQ(out.w[0], 2u);
  EXPECT_EQ(box.events(), 2u);
  EXPECT_TRUE(box.read(out));  // reading does not consume
  EXPECT_EQ(out.w[0], 2u);
  EXPECT_EQ(box.kept_last_reads(), 0u);
}

// Defect 2 of issue 14: the reader spun for as long as the sequence stayed odd. A writer
// stopped mid-copy must cost the reader a bounded time, and it gets the last value it
// read, never the half-written one.
TEST(Mailbox, WriterStoppedMidCopyDoesNotHoldTheReader) {
  Mailbox<Stamped> box;
  box.put(Stamped::of(1));
  Stamped out{};
  ASSERT_TRUE(box.read(out));
  MailboxTestPeer::begin_put(box, Stamped::of(2));

  auto reader = std::async(std::launch::async, [&box] {
    Stamped r{};
    const bool ok = box.read(r);
    return std::make_pair(ok, r);
  });
  const bool returned = reader.wait_for(std::chrono::seconds(2)) == std::future_status::ready;
  // Un-freeze the writer either way, so a reader stuck in the old spin can finish.
  MailboxTestPeer::finish_put(box, Stamped::of(2));
  const auto [ok, r] = reader.get();
  ASSERT_TRUE(returned) << "read() did not return within 2 s while a put() was stopped mid-copy";
  EXPECT_TRUE(ok);
  EXPECT_TRUE(r.consistent());
  EXPECT_EQ(r.w[0], 1u) << "expected the last value read before the put() began";
}

TEST(Mailbox, StoppedWriterSaysKeptLastAndCountsIt) {
  Mailbox<Stamped> box;
  box.put(Stamped::of(5));
  Stamped out{};
  ASSERT_EQ(box.read_newest(out), MailboxRead::kNewest);
  MailboxTestPeer::begin_put(box, Stamped::of(6));
  Stamped kept = Stamped::of(0);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(box.read_newest(kept), MailboxRead::kKeptLast);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(100));
  EXPECT_TRUE(kept.consistent());
  EXPECT_EQ(kept.w[0], 5u);
  EXPECT_EQ(box.kept_last_reads(), 1u);
  MailboxTestPeer::finish_put(box, Stamped::of(6));
  ASSERT_EQ(box.read_newest(out), MailboxRead::kNewest);
  EXPECT_TRUE(out.consistent());
  EXPECT_EQ(out.w[0], 6u);
  EXPECT_EQ(box.kept_last_reads(), 1u);
}

// The very first put() stopped mid-copy: nothing consistent exists yet, so nothing is
// returned (and `out` is not touched), again without spinning.
TEST(Mailbox, FirstPutStoppedMidCopyIsEmpty) {
  Mailbox<Stamped> box;
  MailboxTestPeer::begin_put(box, Stamped::of(3));
  Stamped out = Stamped::of(42);
  EXPECT_EQ(box.read_newest(out), MailboxRead::kEmpty);
  EXPECT_EQ(out.w[0], 42u);
  MailboxTestPeer::finish_put(box, Stamped::of(3));
  EXPECT_EQ(box.read_newest(out), MailboxRead::kNewest);
  EXPECT_EQ(out.w[0], 3u);
}

// A writer thread putting as fast as it can and a reader reading as fast as it can:
// every value read is whole and none goes back in time. Under ThreadSanitizer
// (deploy/run-tests.sh) this is also the data-race check of the sequence lock.
TEST(Mailbox, ConcurrentWriterNeverTearsAValue) {
  Mailbox<Stamped> box;
  constexpr std::uint64_t kPuts = 200'000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t n = 1; n <= kPuts; ++n) box.put(Stamped::of(n));
    done.store(true);
  });
  std::uint64_t reads = 0, torn = 0, backwards = 0, last = 0;
  Stamped out{};
  while (!done.load()) {
    const auto r = box.read_newest(out);
    if (r == MailboxRead::kEmpty) continue;
    ++reads;
    if (!out.consistent()) ++torn;
    if (out.w[0] < last) ++backwards;
    last = out.w[0];
  }
  writer.join();
  ASSERT_EQ(box.read_newest(out), MailboxRead::kNewest);
  EXPECT_EQ(out.w[0], kPuts);
  EXPECT_GT(reads, 0u);
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(box.events(), static_cast<std::uint32_t>(kPuts));
}

TEST(Mailbox, WaitChangeTimesOutAtItsDeadline) {
  Mailbox<Stamped> box;
  const std::uint32_t seen = box.events();
  const std::int64_t t0 = monotonic_ns();
  const std::int64_t deadline = t0 + 30'000'000;
  EXPECT_FALSE(box.wait_change(seen, deadline));
  const std::int64_t t1 = monotonic_ns();
  EXPECT_GE(t1, deadline);
  EXPECT_LT(t1 - deadline, 1'000'000'000) << "slept far past the deadline";
}

TEST(Mailbox, WaitChangeReturnsAtOnceWhenAPutAlreadyHappened) {
  Mailbox<Stamped> box;
  const std::uint32_t seen = box.events();
  box.put(Stamped::of(1));
  const std::int64_t t0 = monotonic_ns();
  EXPECT_TRUE(box.wait_change(seen, t0 + 10'000'000'000));
  EXPECT_LT(monotonic_ns() - t0, 1'000'000'000);
}

TEST(Mailbox, WaitChangeWakesOnAPutFromAnotherThread) {
  Mailbox<Stamped> box;
  const std::uint32_t seen = box.events();
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    box.put(Stamped::of(7));
  });
  const std::int64_t t0 = monotonic_ns();
  const bool woke = box.wait_change(seen, t0 + 10'000'000'000);
  const std::int64_t waited = monotonic_ns() - t0;
  writer.join();
  EXPECT_TRUE(woke);
  EXPECT_LT(waited, 5'000'000'000) << "woken by the deadline, not by put()";
  Stamped out{};
  ASSERT_TRUE(box.read(out));
  EXPECT_EQ(out.w[0], 7u);
}

TEST(Mailbox, WaitChangeWithAPastDeadlineDoesNotSleep) {
  Mailbox<Stamped> box;
  const std::int64_t t0 = monotonic_ns();
  EXPECT_FALSE(box.wait_change(box.events(), t0 - 1'000'000));
  EXPECT_LT(monotonic_ns() - t0, 1'000'000'000);
}

}  // namespace
}  // namespace avf
