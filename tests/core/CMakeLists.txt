# Tests of common/core (avf_core): configuration, periodic loop, the hand-offs (Mailbox,
# Latest). deploy/run-tests.sh also runs them under ThreadSanitizer.
if(AVF_LIBRARY_UNIT_TESTS)  # off where a sanitizer tree runs them (CMakeLists.txt)
  add_executable(avf_core_tests test_config.cpp test_periodic_loop.cpp test_continued_clock.cpp test_mailbox.cpp test_latest.cpp
    test_csv.cpp test_escape.cpp test_resource_check.cpp test_utf8.cpp)
  target_link_libraries(avf_core_tests PRIVATE avf_core GTest::gtest_main avf_warnings)
  gtest_discover_tests(avf_core_tests PROPERTIES LABELS unit)
endif()
