// Path evaluation and projection run in the 1 kHz loop: after a warm-up they must not
// allocate. This file replaces the global operator new (and, without AddressSanitizer,
// malloc), so it is an executable of its own: linked into the shared unit-test binary it
// would count every other test's allocations and collide with any other replacement.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "avf/path/path.hpp"

#if !defined(__SANITIZE_ADDRESS__)
// Eigen's dynamic matrices allocate with malloc, not new: count malloc as well (glibc;
// AddressSanitizer owns malloc, so there only operator new is counted).
extern "C" void* __libc_malloc(std::size_t);
#define AVF_COUNTS_MALLOC 1
#endif

namespace {

void* raw_malloc(std::size_t n) {
#ifdef AVF_COUNTS_MALLOC
  return __libc_malloc(n);
#else
  return std::malloc(n);
#endif
}

std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}

void* allocate(std::size_t n) {
  note();
  if (void* p = raw_malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}

void* allocate_aligned(std::size_t n, std::align_val_t a) {
  note();
  void* p = nullptr;
  if (posix_memalign(&p, std::max(sizeof(void*), static_cast<std::size_t>(a)), n == 0 ? 1 : n) == 0) return p;
  throw std::bad_alloc();
}

// Counts allocations made while it lives.
class AllocationCounter {
 public:
  AllocationCounter() {
    g_allocations = 0;
    g_counting = true;
  }
  ~AllocationCounter() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};

}  // namespace

void* operator new(std::size_t n) { return allocate(n); }
void* operator new[](std::size_t n) { return allocate(n); }
void* operator new(std::size_t n, std::align_val_t a) { return allocate_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return allocate_aligned(n, a); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return raw_malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return raw_malloc(n == 0 ? 1 : n);
}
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

#ifdef AVF_COUNTS_MALLOC
extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
#endif

namespace avf::path {
namespace {

using V = Eigen::Vector3d;

TEST(PathAllocation, TheCounterSeesAllocations) {
  AllocationCounter counter;
  int* volatile p = new int(3);
  delete p;
  EXPECT_EQ(counter.count(), 1);
#ifdef AVF_COUNTS_MALLOC
  void* volatile m = std::malloc(64);
  std::free(m);
  EXPECT_EQ(counter.count(), 2);
#endif
}

TEST(PathAllocation, EvaluateAndProjectAllocateNothing) {
  std::vector<DemoSample> demo;
  for (int i = 0; i <= 8000; ++i) {
    const double th = 4 * M_PI * i / 8000.0;
    demo.push_back({i * 1e-3, V(0.4 + 0.03 * std::cos(th), 0.03 * std::sin(th), 0.1 + 0.004 * th), V(0, 0.2, 1)});
  }
  FitOptions closed_options;
  closed_options.closed = true;
  std::vector<DemoSample> loop;
  for (int i = 0; i <= 6000; ++i) {
    const double th = 2 * M_PI * i / 6000.0;
    loop.push_back({i * 1e-3, V(0.4 + 0.04 * std::cos(th), 0.04 * std::sin(th), 0.1), V(0, 0, 1)});
  }
  const Path open = Path::fit(demo, FitOptions{});
  const Path closed = Path::fit(loop, closed_options);

  for (const Path* path : {&open, &closed}) {
    Frame f;
    double s = 0.01, sink = 0;
    path->evaluate(s, f);  // warm-up
    sink += path->project_local(f.position, s, 0.01) + path->project_global(f.position);
    AllocationCounter counter;
    for (int i = 0; i < 20000; ++i) {
      s += 1.3e-4;  // ~0.13 m/s at 1 kHz, past the end (open) and around (closed)
      path->evaluate(s, f);
      const V x = f.position + 1e-3 * f.e_n - 0.5e-3 * f.e_b;
      s = path->project_local(x, s, 0.01);
      sink += path->position(s).x() + path->normalise(s + 1.0);
      if (i % 100 == 0) sink += path->project_global(x);
      if (!path->closed() && s >= path->length()) s = 0.01;
    }
    EXPECT_EQ(counter.count(), 0) << (path->closed() ? "closed" : "open");
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
}  // namespace avf::path
