find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests of common/: one file per unit.
add_executable(avf_unit_tests
  test_config.cpp
  test_periodic_loop.cpp
  test_fields.cpp
  test_path.cpp)
target_link_libraries(avf_unit_tests PRIVATE avf_dds GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_unit_tests PROPERTIES LABELS unit)

# The path's evaluation and projection allocate nothing: replaces operator new and malloc,
# so it is an executable of its own.
add_executable(avf_path_alloc_tests test_path_alloc.cpp)
target_link_libraries(avf_path_alloc_tests PRIVATE avf_core GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_path_alloc_tests PROPERTIES LABELS unit)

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
add_subdirectory(deploy)

# Documentation that must agree with the code.
add_test(NAME docs_topics_table
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docs_topics_test.sh $<TARGET_FILE:avf-vfctl>
          ${PROJECT_SOURCE_DIR}/docs/topics.md)
add_test(NAME docs_configuration_up_to_date
  COMMAND bash -c "${PROJECT_SOURCE_DIR}/deploy/gen-config-docs.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/configuration.md && diff -u ${PROJECT_SOURCE_DIR}/docs/configuration.md ${CMAKE_CURRENT_BINARY_DIR}/configuration.md && echo '1 passed, 0 failed'")
set_tests_properties(docs_topics_table docs_configuration_up_to_date PROPERTIES LABELS docs)

# The whole simulated lab under the supervisor: heartbeats, restart after SIGKILL, clean stop.
if(TARGET avf-supervisor)
  add_test(NAME supervisor_integration
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/supervisor_integration_test.sh $<TARGET_FILE:avf-supervisor>
            $<TARGET_FILE:avf-vfctl> ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR})
  # RUN_SERIAL: it starts the whole lab (7 processes); beside other wiring tests on 2 cores
  # the restart after SIGKILL was once slower than the wait.
  set_tests_properties(supervisor_integration PROPERTIES LABELS wiring TIMEOUT 120 RUN_SERIAL TRUE
    ENVIRONMENT "AVF_DOMAIN_ID=140")
endif()

# The virtual fixture's law, clutch and engagement (common/include/avf/fixture).
add_executable(avf_fixture_tests test_corridor.cpp test_virtual_fixture.cpp)
target_link_libraries(avf_fixture_tests PRIVATE avf_core GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_fixture_tests PROPERTIES LABELS unit)

# fixture-controller over real DDS with a scripted robot-state stream.
add_executable(fixture_controller_e2e fixture_controller_e2e.cpp)
target_link_libraries(fixture_controller_e2e PRIVATE avf_dds avf_warnings)
add_test(NAME fixture_controller_e2e
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fixture_controller_e2e.sh $<TARGET_FILE:avf-fixture-controller>
          $<TARGET_FILE:fixture_controller_e2e> ${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml)
set_tests_properties(fixture_controller_e2e PROPERTIES LABELS wiring TIMEOUT 120 ENVIRONMENT "AVF_DOMAIN_ID=141")

# path-server with real processes: a demonstration recorded in simulation, restart
# republishing the same active path, a late fixture-controller receiving it.
add_test(NAME path_server_wiring
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/path_server_wiring_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          ${PROJECT_SOURCE_DIR})
set_tests_properties(path_server_wiring PROPERTIES LABELS wiring TIMEOUT 300 ENVIRONMENT "AVF_DOMAIN_ID=152")

# The main job end to end (issue 7): every real process, one subject, Tasks 1-3 free
# then VF, and what its session database must show. 3 to 6 minutes alone on 2 cores.
add_test(NAME sim_lab
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_lab_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_lab PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 1500 ENVIRONMENT "AVF_DOMAIN_ID=153")

# SIGKILL of experiment-logger in the middle of a trial inside the whole lab (issue 7):
# the supervisor restarts it, the session and trial go on, nothing committed is lost.
add_test(NAME sim_lab_logger_kill
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_lab_logger_kill_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_lab_logger_kill PROPERTIES LABELS wiring RUN_SERIAL TRUE TIMEOUT 400
  ENVIRONMENT "AVF_DOMAIN_ID=154")

add_test(NAME vfctl_offline_fit_and_replay
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vfctl_offline_test.sh $<TARGET_FILE:avf-vfctl>)
set_tests_properties(vfctl_offline_fit_and_replay PROPERTIES LABELS unit TIMEOUT 60)

if(AVF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

add_subdirectory(robot)
add_subdirectory(emg)
add_subdirectory(logger)
add_subdirectory(sim)

# path-server's core: library on disk, recorder, task definitions.
add_executable(avf_path_server_tests test_path_library.cpp)
target_link_libraries(avf_path_server_tests PRIVATE avf_core GTest::gtest_main avf_warnings)
target_compile_definitions(avf_path_server_tests PRIVATE AVF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(avf_path_server_tests PROPERTIES LABELS unit)

# The EMG chain over DDS: muscle drive -> myo-bridge -> intent-estimator, calibration via vfctl.
add_test(NAME emg_chain_over_dds
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/emg_chain_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          ${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml)
set_tests_properties(emg_chain_over_dds PROPERTIES LABELS wiring TIMEOUT 120 ENVIRONMENT "AVF_DOMAIN_ID=142")
