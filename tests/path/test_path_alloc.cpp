// Path evaluation and projection run in the 1 kHz loop: after a warm-up they must not
// allocate. This file includes alloc_counter.hpp, which replaces the global operator new
// (and, without AddressSanitizer, malloc), so it is an executable of its own: linked into
// the shared unit-test binary it would collide with any other replacement.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "avf/path/path.hpp"

namespace avf::path {
namespace {

using avf::test::AllocationCounter;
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
