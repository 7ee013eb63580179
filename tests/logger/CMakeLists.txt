# Tests of the experiment-logger (issue 7): its core (common/logger) and the service.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(avf_logger_tests test_metrics.cpp test_record_queue.cpp test_sequence_tracker.cpp
  test_session_logger.cpp test_csv_export.cpp)
target_link_libraries(avf_logger_tests PRIVATE avf_logger GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_logger_tests PROPERTIES LABELS unit TIMEOUT 120)

# A synthetic 1 kHz source of RobotState, FixtureCommand and FixtureState on a task path.
add_executable(avf_logger_test_publisher logger_test_publisher.cpp)
target_link_libraries(avf_logger_test_publisher PRIVATE avf_dds avf_warnings)

# The service over real DDS: sessions, trials, a 1 kHz stream without gaps, metrics,
# vfctl export; and SIGKILL of the logger in the middle of a trial.
foreach(t e2e sigkill)
  add_test(NAME logger_${t}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logger_${t}_test.sh $<TARGET_FILE:avf-experiment-logger>
            $<TARGET_FILE:avf-vfctl> $<TARGET_FILE:avf_logger_test_publisher> ${PROJECT_SOURCE_DIR})
endforeach()
set_tests_properties(logger_e2e PROPERTIES LABELS wiring TIMEOUT 180
  ENVIRONMENT "AVF_DOMAIN_ID=146;FASTDDS_DEFAULT_PROFILES_FILE=${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml")
set_tests_properties(logger_sigkill PROPERTIES LABELS wiring TIMEOUT 180
  ENVIRONMENT "AVF_DOMAIN_ID=147;FASTDDS_DEFAULT_PROFILES_FILE=${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml")
