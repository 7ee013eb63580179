find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests of common/: one file per unit.
add_executable(avf_unit_tests
  test_config.cpp
  test_periodic_loop.cpp
  test_fields.cpp)
target_link_libraries(avf_unit_tests PRIVATE avf_dds GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_unit_tests PROPERTIES LABELS unit)

# Start-up of every service: --help, bad configurations, clean stop on SIGTERM.
set(AVF_SERVICES robot-driver fixture-controller path-server myo-bridge intent-estimator
    experiment-logger sim-operator)
foreach(svc IN LISTS AVF_SERVICES)
  add_test(NAME service_startup_${svc}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/service_startup_test.sh $<TARGET_FILE:avf-${svc}>
            ${PROJECT_SOURCE_DIR}/configs/${svc}.json $<TARGET_FILE:avf-vfctl> ${svc})
  # Each multi-process test gets a DDS domain of its own (see docs/testing.md).
  list(FIND AVF_SERVICES ${svc} _index)
  math(EXPR _domain "120 + ${_index}")
  set_tests_properties(service_startup_${svc} PROPERTIES LABELS wiring TIMEOUT 60
    ENVIRONMENT "AVF_DOMAIN_ID=${_domain};FASTDDS_DEFAULT_PROFILES_FILE=${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml")
endforeach()

add_subdirectory(external)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/deploy/CMakeLists.txt)
  add_subdirectory(deploy)
endif()
