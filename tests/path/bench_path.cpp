// Cost of the path's 1 kHz operations (evaluate, warm-started and cold local projection
// with a 1 cm window, global projection) on paths of 1e3, 1e4 and 1e5 table samples
// (0.2, 2 and 20 m at 0.2 mm), and of fitting a 60 s demonstration at 1 kHz.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "avf/path/path.hpp"

namespace {

using avf::path::DemoSample;
using avf::path::FitOptions;
using avf::path::Frame;
using avf::path::Path;
using V = Eigen::Vector3d;

constexpr double kStep = 2e-4;
constexpr double kRadius = 0.03, kRise = 0.01;  // helix: radius [m], rise per radian [m]

V helix(double s) {
  const double th = s / std::sqrt(kRadius * kRadius + kRise * kRise);
  return {0.4 + kRadius * std::cos(th), kRadius * std::sin(th), 0.1 + kRise * th};
}

// A helix sampled exactly at arc length, n samples (the table the fit would produce).
const Path& helix_path(std::size_t n) {
  static std::map<std::size_t, std::unique_ptr<Path>> cache;
  auto& slot = cache[n];
  if (!slot) {
    const double c = std::sqrt(kRadius * kRadius + kRise * kRise);
    std::vector<Path::Sample> samples(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double s = kStep * static_cast<double>(k);
      const double th = s / c;
      const V t = V(-kRadius * std::sin(th), kRadius * std::cos(th), kRise) / c;
      const V up(0, 0, 1);
      samples[k] = {s, helix(s), t, (up - up.dot(t) * t).normalized()};
    }
    slot = std::make_unique<Path>(Path::from_samples(std::move(samples), false));
  }
  return *slot;
}

// Points near the path (0.5-2 mm off) and the arc length they came from.
struct Probe {
  V x;
  double s;
};
std::vector<Probe> probes(const Path& path, std::size_t count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> s_of(0.0, path.length()), off(-2e-3, 2e-3);
  std::vector<Probe> out;
  Frame f;
  for (std::size_t i = 0; i < count; ++i) {
    const double s = s_of(rng);
    path.evaluate(s, f);
    out.push_back({f.position + off(rng) * f.e_n + off(rng) * f.e_b, s});
  }
  return out;
}

void BM_Evaluate(benchmark::State& state) {
  const Path& path = helix_path(static_cast<std::size_t>(state.range(0)));
  const auto p = probes(path, 4096, 1);
  Frame f;
  std::size_t i = 0;
  for (auto _ : state) {
    path.evaluate(p[i++ & 4095].s, f);
    benchmark::DoNotOptimize(f);
  }
}

// The 1 kHz case: the tool moves ~0.1 mm per tick, the guess is the last result.
void BM_ProjectLocalTracking(benchmark::State& state) {
  const Path& path = helix_path(static_cast<std::size_t>(state.range(0)));
  Frame f;
  double s_true = 0.001, s = s_true;
  for (auto _ : state) {
    s_true += 1e-4;
    if (s_true > path.length() - 0.001) s_true = s = 0.001;
    path.evaluate(s_true, f);
    s = path.project_local(f.position + 1e-3 * f.e_n, s, 0.01);
    benchmark::DoNotOptimize(s);
  }
}

// Worst case inside the window: the guess up to 9 mm off.
void BM_ProjectLocalCold(benchmark::State& state) {
  const Path& path = helix_path(static_cast<std::size_t>(state.range(0)));
  const auto p = probes(path, 4096, 2);
  std::size_t i = 0;
  for (auto _ : state) {
    const Probe& q = p[i++ & 4095];
    const double guess = q.s + ((i & 1) ? 9e-3 : -9e-3);
    benchmark::DoNotOptimize(path.project_local(q.x, guess, 0.01));
  }
}

void BM_ProjectGlobal(benchmark::State& state) {
  const Path& path = helix_path(static_cast<std::size_t>(state.range(0)));
  const auto p = probes(path, 4096, 3);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(path.project_global(p[i++ & 4095].x));
}

// A 60 s demonstration at 1 kHz (60000 samples, ~1.6 m) with noise and tremor.
void BM_Fit60s(benchmark::State& state) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 2e-4);
  std::vector<DemoSample> demo;
  for (int i = 0; i < 60000; ++i) {
    const double t = i * 1e-3, th = 0.5 * t;
    V p(0.4 + 0.05 * std::cos(th) + 0.01 * std::cos(3.1 * th), 0.05 * std::sin(th) + 0.01 * std::sin(2.3 * th),
        0.2 + 0.01 * std::sin(0.7 * th));
    p += V(noise(rng), noise(rng), noise(rng)) + 5e-4 * std::sin(2 * M_PI * 10 * t) * V(1, -0.5, 0.7).normalized();
    demo.push_back({t, p, V(0.1, 0.2, 1)});
  }
  for (auto _ : state) benchmark::DoNotOptimize(Path::fit(demo, FitOptions{}));
}

}  // namespace

BENCHMARK(BM_Evaluate)->Arg(1000)->Arg(10000)->Arg(100000);
BENCHMARK(BM_ProjectLocalTracking)->Arg(1000)->Arg(10000)->Arg(100000);
BENCHMARK(BM_ProjectLocalCold)->Arg(1000)->Arg(10000)->Arg(100000);
BENCHMARK(BM_ProjectGlobal)->Arg(1000)->Arg(10000)->Arg(100000);
BENCHMARK(BM_Fit60s)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
