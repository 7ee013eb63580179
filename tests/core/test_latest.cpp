// Latest: the try-lock hand-off of the newest value into the control thread. try_take()
// hands each version once, never blocks while the producer holds the lock (it keeps the
// last value instead), and never sees a half-assigned value.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "avf/core/latest.hpp"

namespace avf {
namespace {

struct Stamped {
  std::uint64_t w[6] = {};
  static Stamped of(std::uint64_t n) {
    Stamped s;
    for (auto& x : s.w) x = n;
    return s;
  }
  bool consistent() const {
    for (auto x : w) {
      if (x != w[0]) return false;
    }
    return true;
  }
};

TEST(Latest, NothingToTakeBeforeThePut) {
  Latest<Stamped> box;
  Stamped out = Stamped::of(9);
  std::uint64_t seen = 0;
  EXPECT_FALSE(box.try_take(out, seen));
  EXPECT_EQ(out.w[0], 9u);
  EXPECT_EQ(seen, 0u);
  EXPECT_EQ(box.version(), 0u);
}

TEST(Latest, EachVersionIsTakenOnce) {
  Latest<Stamped> box;
  std::uint64_t seen = 0;
  Stamped out;
  box.put(Stamped::of(1));
  box.put(Stamped::of(2));
  ASSERT_TRUE(box.try_take(out, seen));
  EXPECT_EQ(out.w[0], 2u);  // the newest; the older one is overwritten, not queued
  EXPECT_EQ(seen, 2u);
  EXPECT_FALSE(box.try_take(out, seen));
  EXPECT_EQ(out.w[0], 2u);  // kept
  box.put(Stamped::of(3));
  ASSERT_TRUE(box.try_take(out, seen));
  EXPECT_EQ(out.w[0], 3u);
  EXPECT_EQ(seen, 3u);
}

TEST(Latest, GetCopiesWithoutConsuming) {
  Latest<Stamped> box;
  box.put(Stamped::of(4));
  Stamped out;
  EXPECT_EQ(box.get(out), 1u);
  EXPECT_EQ(out.w[0], 4u);
  EXPECT_EQ(box.version(), 1u);
  std::uint64_t seen = 0;
  EXPECT_TRUE(box.try_take(out, seen));  // get() did not take it
}

// A value whose assignment stops while a flag in its source says so: put() then holds
// the lock for as long as the test wants, deterministically.
std::atomic<bool> g_in_assignment{false};
std::atomic<bool> g_release{false};

struct SlowToAssign {
  std::uint64_t v = 0;
  bool stall = false;  // not copied: only the put() of this very value stalls
  SlowToAssign() = default;
  SlowToAssign(std::uint64_t value, bool stall_put) : v(value), stall(stall_put) {}
  SlowToAssign(const SlowToAssign& o) : v(o.v) {}
  SlowToAssign& operator=(const SlowToAssign& o) {
    if (o.stall) {
      g_in_assignment.store(true);
      while (!g_release.load()) std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    v = o.v;
    return *this;
  }
};

TEST(Latest, TryTakeNeverBlocksWhileTheProducerHoldsTheLock) {
  Latest<SlowToAssign> box;
  box.put(SlowToAssign(1, false));
  SlowToAssign out;
  std::uint64_t seen = 0;
  ASSERT_TRUE(box.try_take(out, seen));
  g_in_assignment = false;
  g_release = false;
  std::thread producer([&] { box.put(SlowToAssign(2, true)); });
  while (!g_in_assignment.load()) std::this_thread::yield();

  // The producer is inside put(), holding the lock: the consumer keeps its last value.
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 1000; ++i) EXPECT_FALSE(box.try_take(out, seen));
  const auto took = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(out.v, 1u);
  EXPECT_EQ(seen, 1u);
  EXPECT_LT(took, std::chrono::milliseconds(500)) << "try_take() waited for the lock";

  g_release = true;
  producer.join();
  ASSERT_TRUE(box.try_take(out, seen));
  EXPECT_EQ(out.v, 2u);
  EXPECT_EQ(seen, 2u);
}

// A producer putting as fast as it can: what the consumer takes is whole, and versions
// and values only go forward. Under ThreadSanitizer this is also the data-race check.
TEST(Latest, ConcurrentProducerNeverTearsAValue) {
  Latest<Stamped> box;
  constexpr std::uint64_t kPuts = 100'000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t n = 1; n <= kPuts; ++n) box.put(Stamped::of(n));
    done.store(true);
  });
  std::uint64_t seen = 0, last_seen = 0, taken = 0, torn = 0, backwards = 0;
  Stamped out;
  while (!done.load()) {
    if (!box.try_take(out, seen)) continue;
    ++taken;
    if (!out.consistent()) ++torn;
    if (seen <= last_seen) ++backwards;
    if (out.w[0] != seen) ++torn;  // value n is version n
    last_seen = seen;
  }
  producer.join();
  ASSERT_TRUE(box.try_take(out, seen) || seen == kPuts);
  EXPECT_EQ(box.get(out), kPuts);
  EXPECT_EQ(out.w[0], kPuts);
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
}

}  // namespace
}  // namespace avf
