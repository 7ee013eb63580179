// The robot's 1 kHz path allocates nothing after a warm-up tick: model evaluation (KDL
// FK, Jacobians, M, C, g), the force observer, the safety stage, the controller and one
// simulation step. This executable replaces the global operator new (and glibc's malloc,
// which Eigen's dynamic KDL arrays use), so it stands alone.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "avf/robot/driver.hpp"
#include "closed_loop.hpp"

#if !defined(__SANITIZE_ADDRESS__)
extern "C" void* __libc_malloc(std::size_t);
#define AVF_ROBOT_COUNT_MALLOC 1
#endif

namespace {

std::atomic<bool> counting{false};
std::atomic<long> allocations{0};

void count_one() {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
}

void* plain_alloc(std::size_t n) {
#ifdef AVF_ROBOT_COUNT_MALLOC
  return __libc_malloc(n == 0 ? 1 : n);
#else
  return std::malloc(n == 0 ? 1 : n);
#endif
}

void* counted(std::size_t n) {
  count_one();
  if (void* p = plain_alloc(n)) return p;
  throw std::bad_alloc();
}

void* counted_aligned(std::size_t n, std::align_val_t a) {
  count_one();
  void* p = nullptr;
  const std::size_t alignment = std::max(sizeof(void*), static_cast<std::size_t>(a));
  if (posix_memalign(&p, alignment, n == 0 ? 1 : n) == 0) return p;
  throw std::bad_alloc();
}

struct Counting {
  Counting() { allocations = 0; counting = true; }
  ~Counting() { counting = false; }
  long count() const { return allocations.load(); }
};

}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { count_one(); return plain_alloc(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { count_one(); return plain_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

#ifdef AVF_ROBOT_COUNT_MALLOC
extern "C" void* malloc(std::size_t n) {
  count_one();
  return __libc_malloc(n);
}
#endif

namespace {

using namespace avf::robot;
using avf::robot::testing::ClosedLoop;
using avf::robot::testing::miro_params;

TEST(RobotAllocation, TheCounterSeesAllocations) {
  Counting c;
  int* volatile p = new int(1);
  delete p;
  EXPECT_EQ(c.count(), 1);
#ifdef AVF_ROBOT_COUNT_MALLOC
  void* volatile m = std::malloc(32);
  std::free(m);
  EXPECT_EQ(c.count(), 2);
#endif
}

TEST(RobotAllocation, TheWholeTickAllocatesNothing) {
  ClosedLoop loop;  // noise on, plane on, both integrator paths below
  loop.plant.set_hand_wrench(Eigen::Vector3d(1.0, 0.5, -2.0));
  loop.f_ve_command = Eigen::Vector3d(0.0, 0.0, -3.0);
  loop.tick();  // warm-up
  long n = 0;
  {
    Counting c;
    for (int i = 0; i < 2000; ++i) loop.tick();  // pivots, touches the plane
    n = c.count();
  }
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(loop.plant.state().in_contact);
}

TEST(RobotAllocation, SemiImplicitStepAndSafetyFallbacksAllocateNothing) {
  SimParams s;
  s.integrator = "semi_implicit";
  s.substeps = 4;
  ClosedLoop loop(s);
  loop.tick();
  long n = 0;
  {
    Counting c;
    for (int i = 0; i < 500; ++i) {
      loop.f_ve_command = (i % 7 == 0) ? Eigen::Vector3d(std::nan(""), 0, 0) : Eigen::Vector3d(30, 0, 0);
      loop.enable = (i % 50) < 40;
      loop.tick();
    }
    n = c.count();
  }
  EXPECT_EQ(n, 0);
}

TEST(RobotAllocation, TheDriverTickAllocatesNothingInAnyMode) {
  // robot-driver's sense()/act() through watchdog, SAFE, IDLE, rejected commands and a
  // FAULT (injected joint speed), on the simulation backend.
  SimPlant plant;
  plant.configure(miro_params(), SimParams{});
  plant.reset();
  SimBackend backend(plant);
  DriverParams p;
  p.model = miro_params();
  p.fault_clear_s = 0.05;
  Driver d;
  d.configure(p, backend);
  ASSERT_EQ(d.start(), "");
  std::uint64_t seq = 0;
  auto tick = [&](bool cmd, const Eigen::Vector3d& f, bool enable) {
    d.sense(seq);
    d.act({.received = cmd, .seq = seq, .f_ve = f, .engaged = true}, enable);
    ++seq;
  };
  tick(true, Eigen::Vector3d(1, 0, 0), true);  // warm-up
  long n = 0;
  {
    Counting c;
    for (int i = 0; i < 300; ++i) tick(true, Eigen::Vector3d(2, 1, -1), true);
    for (int i = 0; i < 100; ++i) tick(false, Eigen::Vector3d::Zero(), true);   // -> SAFE
    for (int i = 0; i < 50; ++i) tick(true, Eigen::Vector3d(std::nan(""), 0, 0), true);
    for (int i = 0; i < 50; ++i) tick(true, Eigen::Vector3d(0, 0, 1e6), false);  // IDLE, rejected
    VectorJ qd = VectorJ::Zero();
    qd(6) = 3.0;
    plant.reset(plant.state().q, qd);                                            // -> FAULT
    for (int i = 0; i < 200; ++i) tick(true, Eigen::Vector3d(1, 0, 0), i > 150);
    n = c.count();
  }
  EXPECT_EQ(n, 0);
  EXPECT_EQ(d.counters().safe_mode_entries, 1u);
  EXPECT_EQ(d.counters().fault_entries, 1u);
  EXPECT_EQ(d.counters().rejected_commands, 100u);
}

}  // namespace
