# Benchmarks (Google Benchmark): speed targets are measured here, never asserted in tests.
# Run: build/bin/bench_fixture  (docs/benchmarks.md lists them and the figures seen).
find_package(benchmark REQUIRED)

add_executable(bench_fixture bench_fixture.cpp)
target_link_libraries(bench_fixture PRIVATE avf_core benchmark::benchmark avf_warnings)

add_executable(bench_path bench_path.cpp)
target_link_libraries(bench_path PRIVATE avf_core benchmark::benchmark avf_warnings)
