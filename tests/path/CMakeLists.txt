# Tests of common/path (avf_path): one file per unit.
if(AVF_LIBRARY_UNIT_TESTS)  # off where a sanitizer tree runs them (CMakeLists.txt)
  add_executable(avf_path_tests test_path.cpp test_path_bspline.cpp test_path_fit.cpp test_path_json.cpp
    test_library.cpp test_recorder.cpp test_tasks.cpp test_path_server_core.cpp)
  target_link_libraries(avf_path_tests PRIVATE avf_path GTest::gtest_main avf_warnings)
  target_compile_definitions(avf_path_tests PRIVATE AVF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(avf_path_tests PROPERTIES LABELS unit)
endif()

# The path's evaluation and projection allocate nothing: replaces operator new and malloc,
# so it is an executable of its own.
add_executable(avf_path_alloc_tests test_path_alloc.cpp)
target_link_libraries(avf_path_alloc_tests PRIVATE avf_path GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_path_alloc_tests PROPERTIES LABELS unit)

# Benchmark (not a test; docs/benchmarks.md): evaluation, projection, fit.
if(AVF_BUILD_BENCHMARKS)
  add_executable(bench_path bench_path.cpp)
  target_link_libraries(bench_path PRIVATE avf_path benchmark::benchmark avf_warnings)
endif()
