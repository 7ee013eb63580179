# Tests of deploy/: the supervisor's units, the supervisor as a process, the systemd units.
# All labelled "deploy"; each finishes in a few seconds.

find_package(GTest REQUIRED)
include(GoogleTest)

# Units of the supervisor, in-process.
add_executable(avf_deploy_unit_tests
  test_launch_file.cpp
  test_restart_backoff.cpp
  test_line_prefixer.cpp
  test_status_file.cpp
  test_child_process.cpp)
target_link_libraries(avf_deploy_unit_tests PRIVATE avf_supervisor_core GTest::gtest_main avf_warnings)
target_compile_definitions(avf_deploy_unit_tests PRIVATE AVF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(avf_deploy_unit_tests
  TEST_PREFIX "deploy."
  PROPERTIES LABELS deploy TIMEOUT 30)

# avf-supervisor as a process, on launch files of sleep and sh.
add_executable(avf_deploy_supervisor_tests test_supervisor.cpp)
target_link_libraries(avf_deploy_supervisor_tests PRIVATE
  GTest::gtest_main nlohmann_json::nlohmann_json avf_warnings)
target_compile_definitions(avf_deploy_supervisor_tests PRIVATE
  AVF_SUPERVISOR_EXE="$<TARGET_FILE:avf-supervisor>"
  AVF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(avf_deploy_supervisor_tests avf-supervisor)
gtest_discover_tests(avf_deploy_supervisor_tests
  TEST_PREFIX "deploy."
  PROPERTIES LABELS deploy TIMEOUT 30)

# The systemd units as installed: settings and paths.
set(_check_units ${CMAKE_CURRENT_SOURCE_DIR}/test_systemd_units.sh)
add_test(NAME deploy.systemd_unit_contents
  COMMAND ${_check_units} contents ${AVF_SYSTEMD_UNIT_DIR}
          ${CMAKE_INSTALL_FULL_BINDIR} ${AVF_CONFIG_INSTALL_DIR})
set_tests_properties(deploy.systemd_unit_contents PROPERTIES LABELS deploy TIMEOUT 30)

# `systemd-analyze verify` checks that ExecStart binaries exist, so it runs on a copy of
# the units whose ExecStart names the build tree's binaries. A service not built yet is
# stood in for by /bin/true, so the rest of its unit is still verified.
set(_unit_executables)
foreach(svc IN LISTS AVF_SYSTEMD_SERVICES)
  if(TARGET avf-${svc})
    list(APPEND _unit_executables ${svc} $<TARGET_FILE:avf-${svc}>)
  else()
    message(STATUS "tests/deploy: no target avf-${svc}; its unit is verified with /bin/true")
    list(APPEND _unit_executables ${svc} /bin/true)
  endif()
endforeach()
set(_verify_dir ${CMAKE_CURRENT_BINARY_DIR}/systemd-verify)
avf_configure_systemd_units(OUTPUT_DIR ${_verify_dir} EXECUTABLES ${_unit_executables})
add_test(NAME deploy.systemd_analyze_verify COMMAND ${_check_units} verify ${_verify_dir})
set_tests_properties(deploy.systemd_analyze_verify PROPERTIES
  LABELS deploy TIMEOUT 30 SKIP_RETURN_CODE 77)
