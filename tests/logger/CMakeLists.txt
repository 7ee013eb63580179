# Tests of common/logger (avf_logger), the experiment-logger's core. The service over
# real DDS: tests/wiring/logger_*_test.sh.
if(AVF_LIBRARY_UNIT_TESTS)  # off where a sanitizer tree runs them (CMakeLists.txt)
  add_executable(avf_logger_tests test_metrics.cpp test_record_queue.cpp test_sequence_tracker.cpp
    test_session_logger.cpp test_csv_export.cpp test_trial_reference.cpp test_session_control.cpp)
  target_link_libraries(avf_logger_tests PRIVATE avf_logger GTest::gtest_main avf_warnings)
  target_compile_definitions(avf_logger_tests PRIVATE AVF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(avf_logger_tests PROPERTIES LABELS unit TIMEOUT 120)
endif()

# The logger's resident memory over trials of several lengths (docs/logger.md, "Memory of
# the trial stop"): a benchmark, run by hand, not a test.
add_executable(bench_logger_trial_memory bench_trial_memory.cpp)
target_link_libraries(bench_logger_trial_memory PRIVATE avf_logger avf_warnings)
