// Per-tick cost of the full fixture update (frame lookup, law, clutch, mass; with the
// clutch open also the warm-started projection) on paths of 1e3, 1e4 and 1e5 table
// samples. The warm-started tick should not grow with the path size.
#include <benchmark/benchmark.h>

#include <cmath>

#include "avf/fixture/virtual_fixture.hpp"

namespace {

// A planar spiral-free wavy curve of n samples at 0.2 mm spacing, built directly as a
// table (the fit is benchmarked in bench_path).
avf::path::Path wavy_path(std::size_t n) {
  std::vector<avf::path::Path::Sample> samples(n);
  const double step = 2e-4;
  // x advances, y oscillates with a 5 cm wavelength: curvature everywhere.
  Eigen::Vector3d p(0, 0, 0);
  double s = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double th = 0.6 * std::sin(2 * M_PI * s / 0.05);
    const Eigen::Vector3d t(std::cos(th), std::sin(th), 0);
    samples[i] = {s, p, t, Eigen::Vector3d::UnitZ()};
    p += t * step;
    s += step;
  }
  return avf::path::Path::from_samples(std::move(samples), false);
}

void run(benchmark::State& state, bool clutch_open) {
  const auto path = wavy_path(static_cast<std::size_t>(state.range(0)));
  avf::fixture::VirtualFixture vf;
  vf.configure({});
  vf.set_path(&path);
  avf::fixture::FixtureInput in;
  avf::fixture::FixtureOutput out;
  avf::path::Frame f;
  double s = 0.01;
  for (auto _ : state) {
    // The tool walks along the path 1 mm off it at 5 cm/s.
    s += 5e-5;
    if (s > path.length() - 0.01) s = 0.01;
    path.evaluate(s, f);
    in.stamp_ns += 1'000'000;
    in.x = f.position + 0.001 * f.e_b;
    in.x_dot = 0.05 * f.e_t;
    in.clutch_open = clutch_open;
    vf.update(in, out);
    benchmark::DoNotOptimize(out.f_ve);
  }
  state.counters["samples"] = static_cast<double>(state.range(0));
}

void BM_FixtureTickEngaged(benchmark::State& state) { run(state, false); }
void BM_FixtureTickWidening(benchmark::State& state) { run(state, true); }

BENCHMARK(BM_FixtureTickEngaged)->Arg(1000)->Arg(10000)->Arg(100000);
BENCHMARK(BM_FixtureTickWidening)->Arg(1000)->Arg(10000)->Arg(100000);

}  // namespace

BENCHMARK_MAIN();
