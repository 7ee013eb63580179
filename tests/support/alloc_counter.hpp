// Counts heap allocations, for the tests that prove a 1 kHz path allocates nothing after
// a warm-up (STYLE.md, "The 1 kHz path"; Drake's LimitMalloc).
//
// INCLUDE THIS FROM EXACTLY ONE .cpp OF AN EXECUTABLE. It does not only declare: it
// defines replacements of the global operator new and operator delete (plain, array,
// aligned, nothrow and sized forms) and, without AddressSanitizer, of glibc's malloc.
// The standard forbids declaring replacement functions inline, so these are ordinary
// definitions: a second .cpp of the same executable that includes this header is a
// duplicate definition at link time, and a replacement defined elsewhere in the
// executable collides with these. Every test linked into that executable runs under the
// replacement (it counts only inside an AllocationCounter, so the others are unaffected),
// which is why the allocation tests are mostly executables of their own.
//
// What is counted: every call of operator new (any form) and, where malloc is replaced
// (AVF_COUNTS_MALLOC is defined), every malloc — Eigen's dynamic matrices and KDL's
// arrays allocate with malloc, not new. calloc, realloc and posix_memalign called
// directly are not counted. Counting is process-wide: an allocation on any thread while
// a counter lives is counted, not only the calling thread's.
//
// Under AddressSanitizer or ThreadSanitizer, which own malloc, only operator new is
// counted.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define AVF_ALLOC_COUNTER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)  // Clang's spelling of __SANITIZE_ADDRESS__
#define AVF_ALLOC_COUNTER_ASAN 1
#endif
#endif

#if !defined(AVF_ALLOC_COUNTER_ASAN)
// glibc's own allocator behind malloc: the replacement of malloc below calls it.
extern "C" void* __libc_malloc(std::size_t);
#define AVF_COUNTS_MALLOC 1
#endif

namespace avf::test {

// Counts the allocations made while it lives (see the top of this file for which).
// Construction resets the count to zero and destruction stops counting, so counters do
// not nest: at most one lives at a time.
class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  // Allocations since construction.
  long count() const;
};

namespace detail {

inline std::atomic<bool> counting{false};
inline std::atomic<long> allocations{0};

inline void count_one() {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
}

// Allocates without counting: the replaced malloc would count a second time.
inline void* uncounted_malloc(std::size_t n) {
#ifdef AVF_COUNTS_MALLOC
  return __libc_malloc(n == 0 ? 1 : n);
#else
  return std::malloc(n == 0 ? 1 : n);
#endif
}

inline void* counted_new(std::size_t n) {
  count_one();
  if (void* p = uncounted_malloc(n)) return p;
  throw std::bad_alloc();
}

inline void* counted_new_aligned(std::size_t n, std::align_val_t a) {
  count_one();
  void* p = nullptr;
  const std::size_t alignment = std::max(sizeof(void*), static_cast<std::size_t>(a));
  if (posix_memalign(&p, alignment, n == 0 ? 1 : n) == 0) return p;
  throw std::bad_alloc();
}

}  // namespace detail

inline AllocationCounter::AllocationCounter() {
  detail::allocations = 0;
  detail::counting = true;
}
inline AllocationCounter::~AllocationCounter() { detail::counting = false; }
inline long AllocationCounter::count() const { return detail::allocations.load(); }

}  // namespace avf::test

// Every block below comes from malloc or posix_memalign and goes back through free; GCC
// cannot see that new and delete are replaced together and warns at each new/delete pair
// it inlines in the including file, so the warning stays off for the rest of that file.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) { return avf::test::detail::counted_new(n); }
void* operator new[](std::size_t n) { return avf::test::detail::counted_new(n); }
void* operator new(std::size_t n, std::align_val_t a) { return avf::test::detail::counted_new_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return avf::test::detail::counted_new_aligned(n, a); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  avf::test::detail::count_one();
  return avf::test::detail::uncounted_malloc(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  avf::test::detail::count_one();
  return avf::test::detail::uncounted_malloc(n);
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
  avf::test::detail::count_one();
  return __libc_malloc(n);
}
#endif
