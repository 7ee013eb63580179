# Real processes over real DDS: each test starts one service or a few, on a DDS domain of
# its own (docs/testing.md lists them), and checks what crosses the wire.
set(_qos ${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml)

# Start-up of every service: --help, bad configurations, clean stop on SIGTERM.
set(AVF_SERVICES robot-driver fixture-controller path-server myo-bridge intent-estimator
    experiment-logger sim-operator)
foreach(svc IN LISTS AVF_SERVICES)
  add_test(NAME service_startup_${svc}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/service_startup_test.sh $<TARGET_FILE:avf-${svc}>
            ${PROJECT_SOURCE_DIR}/configs/${svc}.json $<TARGET_FILE:avf-vfctl> ${svc})
  list(FIND AVF_SERVICES ${svc} _index)
  math(EXPR _domain "20 + ${_index}")
  set_tests_properties(service_startup_${svc} PROPERTIES LABELS wiring TIMEOUT 60
    ENVIRONMENT "AVF_DOMAIN_ID=${_domain};FASTDDS_DEFAULT_PROFILES_FILE=${_qos}")
endforeach()

# The whole simulated lab under the supervisor: heartbeats, restart after SIGKILL, clean stop.
add_test(NAME supervisor_integration
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/supervisor_integration_test.sh $<TARGET_FILE:avf-supervisor>
          $<TARGET_FILE:avf-vfctl> ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR})
# RUN_SERIAL: it starts the whole lab (7 processes); beside other wiring tests on 2 cores
# the restart after SIGKILL was once slower than the wait.
set_tests_properties(supervisor_integration PROPERTIES LABELS wiring TIMEOUT 120 RUN_SERIAL TRUE
  ENVIRONMENT "AVF_DOMAIN_ID=40")

# fixture-controller over real DDS with a scripted robot-state stream.
add_executable(fixture_controller_e2e fixture_controller_e2e.cpp)
target_link_libraries(fixture_controller_e2e PRIVATE avf_dds avf_warnings)
add_test(NAME fixture_controller_e2e
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fixture_controller_e2e.sh $<TARGET_FILE:avf-fixture-controller>
          $<TARGET_FILE:fixture_controller_e2e> ${_qos})
set_tests_properties(fixture_controller_e2e PROPERTIES LABELS wiring TIMEOUT 120 ENVIRONMENT "AVF_DOMAIN_ID=41")

# The EMG chain over DDS: muscle drive -> myo-bridge -> intent-estimator, calibration via vfctl.
add_test(NAME emg_chain_over_dds
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/emg_chain_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${_qos})
set_tests_properties(emg_chain_over_dds PROPERTIES LABELS wiring TIMEOUT 120 ENVIRONMENT "AVF_DOMAIN_ID=42")

# avf-myo-bridge with source "myo" on a pseudo-terminal served by the emulated BLED112 +
# Myo (tests/emg/bled112_emulator.*), replaying a real recording.
add_test(NAME myo_bridge_over_pty_dds
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/myo_bridge_pty_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          ${_qos} ${PROJECT_SOURCE_DIR}/tests/emg/data/libemg_emg_data_myo.csv)
set_tests_properties(myo_bridge_over_pty_dds PROPERTIES LABELS wiring TIMEOUT 120 ENVIRONMENT "AVF_DOMAIN_ID=43")
# The same with garbage on the port: counted in the heartbeat, a warning every 10 s.
add_test(NAME myo_bridge_garbage_on_pty
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/myo_bridge_garbage_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          ${_qos} ${PROJECT_SOURCE_DIR}/tests/emg/data/libemg_emg_data_myo.csv)
set_tests_properties(myo_bridge_garbage_on_pty PROPERTIES LABELS wiring TIMEOUT 120 ENVIRONMENT "AVF_DOMAIN_ID=58")

# experiment-logger over real DDS: sessions, trials, a 1 kHz stream without gaps, metrics,
# vfctl export; and SIGKILL of the logger in the middle of a trial. The publisher is a
# synthetic 1 kHz source of RobotState, FixtureCommand and FixtureState on a task path.
add_executable(avf_logger_test_publisher logger_test_publisher.cpp)
target_link_libraries(avf_logger_test_publisher PRIVATE avf_dds avf_warnings)
foreach(t e2e sigkill)
  add_test(NAME logger_${t}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logger_${t}_test.sh $<TARGET_FILE:avf-experiment-logger>
            $<TARGET_FILE:avf-vfctl> $<TARGET_FILE:avf_logger_test_publisher> ${PROJECT_SOURCE_DIR})
endforeach()
set_tests_properties(logger_e2e PROPERTIES LABELS wiring TIMEOUT 180
  ENVIRONMENT "AVF_DOMAIN_ID=46;FASTDDS_DEFAULT_PROFILES_FILE=${_qos}")
set_tests_properties(logger_sigkill PROPERTIES LABELS wiring TIMEOUT 180
  ENVIRONMENT "AVF_DOMAIN_ID=47;FASTDDS_DEFAULT_PROFILES_FILE=${_qos}")
# The outages in the record: a publisher killed and restarted twice during a trial (gaps
# with reason writer_lost, counted in the summaries), then the logger itself.
add_test(NAME logger_outages
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logger_outage_test.sh $<TARGET_FILE:avf-experiment-logger>
          $<TARGET_FILE:avf-vfctl> $<TARGET_FILE:avf_logger_test_publisher> ${PROJECT_SOURCE_DIR})
set_tests_properties(logger_outages PROPERTIES LABELS wiring TIMEOUT 180
  ENVIRONMENT "AVF_DOMAIN_ID=56;FASTDDS_DEFAULT_PROFILES_FILE=${_qos}")

# A stopped reader of RobotState (path-server, SIGSTOP 2 s) during a lockstep trial: the
# logger's record of the control topics stays true (every sample missing by seq in a gap
# row). By hand, STOPPED=experiment-logger and CONTROL_RELIABLE=2000 show the loss of a
# logger that does not drain its socket and what a reliable control writer repairs
# (docs/logger.md, "Losses while another process is stopped").
add_test(NAME logger_stopped_reader
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logger_stopped_reader_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          ${PROJECT_SOURCE_DIR})
set_tests_properties(logger_stopped_reader PROPERTIES LABELS wiring TIMEOUT 180 ENVIRONMENT "AVF_DOMAIN_ID=86")

# robot-driver through real processes: lockstep = real time, watchdog, rejected commands.
add_executable(driver_responder driver_responder.cpp)
target_link_libraries(driver_responder PRIVATE avf_dds avf_warnings)
add_test(NAME robot_driver_clock_and_watchdog
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/robot_driver_clock_test.sh $<TARGET_FILE:avf-robot-driver>
          $<TARGET_FILE:driver_responder> $<TARGET_FILE:avf-vfctl> ${PROJECT_SOURCE_DIR})
set_tests_properties(robot_driver_clock_and_watchdog PROPERTIES LABELS wiring TIMEOUT 240
  ENVIRONMENT "AVF_DOMAIN_ID=50")
# The watchdog in lockstep: a SIGKILLed responder makes the driver SAFE after exactly
# missed_ticks_to_safe ticks within a second of wall clock; a new one makes it ACTIVE again.
add_test(NAME robot_driver_lockstep_watchdog
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/robot_driver_lockstep_watchdog_test.sh $<TARGET_FILE:avf-robot-driver>
          $<TARGET_FILE:driver_responder> ${PROJECT_SOURCE_DIR})
set_tests_properties(robot_driver_lockstep_watchdog PROPERTIES LABELS wiring TIMEOUT 180
  ENVIRONMENT "AVF_DOMAIN_ID=55")
# The same with the simulated lab's 1 s lockstep wait, for a SIGKILL and for a SIGSTOP:
# the responder's writer liveliness (0.3 s lease) ends the wait, so SAFE comes within
# 0.8 s of wall clock (0.53 s measured), before a SIGCONT or, mostly, a supervisor's
# restart (0.64 s at the fastest seen); two full waits took 2.2 s.
foreach(signal KILL STOP)
  string(TOLOWER ${signal} lower)
  add_test(NAME robot_driver_lockstep_watchdog_lab_${lower}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/robot_driver_lockstep_watchdog_test.sh $<TARGET_FILE:avf-robot-driver>
            $<TARGET_FILE:driver_responder> ${PROJECT_SOURCE_DIR})
  if(signal STREQUAL KILL)
    set(domain 63)
  else()
    set(domain 64)
  endif()
  set_tests_properties(robot_driver_lockstep_watchdog_lab_${lower} PROPERTIES LABELS wiring TIMEOUT 180
    ENVIRONMENT "AVF_DOMAIN_ID=${domain};LOCKSTEP_TIMEOUT_S=1.0;LOCKSTEP_GONE_WAIT_S=0.010;WALL_LIMIT_S=0.8;FAULT_SIGNAL=${signal}")
endforeach()

# --check-config runs what the start runs: bad URDFs and QoS files make both exit 2 with
# the same message naming the key; the good configuration is valid and starts.
add_test(NAME config_check_robot_driver
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/config_check_test.sh $<TARGET_FILE:avf-robot-driver>
          $<TARGET_FILE:avf-vfctl> ${PROJECT_SOURCE_DIR})
set_tests_properties(config_check_robot_driver PROPERTIES LABELS wiring TIMEOUT 180
  ENVIRONMENT "AVF_DOMAIN_ID=61;FASTDDS_DEFAULT_PROFILES_FILE=${_qos}")

# The same for every other service: the directories and files their configurations name
# (path library, default task, session directory, task files, EMG replay, calibration and
# parameter state files).
add_test(NAME config_check_services
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/config_check_services_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          ${PROJECT_SOURCE_DIR})
set_tests_properties(config_check_services PROPERTIES LABELS wiring TIMEOUT 300)

# path-server with real processes: a demonstration recorded in simulation, restart
# republishing the same active path, a late fixture-controller receiving it.
add_test(NAME path_server_wiring
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/path_server_wiring_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          ${PROJECT_SOURCE_DIR})
set_tests_properties(path_server_wiring PROPERTIES LABELS wiring TIMEOUT 300 ENVIRONMENT "AVF_DOMAIN_ID=52")
# vfctl path import of real path files (~200 KB, ~2 MB) over DDS into path-server.
add_test(NAME path_import_wiring
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/path_import_wiring_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
          ${PROJECT_SOURCE_DIR})
set_tests_properties(path_import_wiring PROPERTIES LABELS wiring TIMEOUT 120 ENVIRONMENT "AVF_DOMAIN_ID=57")

# vfctl's offline commands (no DDS): path fit and fixture replay on files.
add_test(NAME vfctl_offline_fit_and_replay
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vfctl_offline_test.sh $<TARGET_FILE:avf-vfctl>)
set_tests_properties(vfctl_offline_fit_and_replay PROPERTIES LABELS unit TIMEOUT 60)

# An external tool of another DDS vendor (Cyclone DDS) subscribing to our topics.
add_subdirectory(external)

# Every command acknowledged (issue 15): vfctl against robot-driver, fixture-controller and
# experiment-logger: refusals with reasons, the force budget, revisions, a restart.
add_test(NAME vfctl_commands_acknowledged
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vfctl_commands_test.sh $<TARGET_FILE_DIR:avf-vfctl> ${PROJECT_SOURCE_DIR})
set_tests_properties(vfctl_commands_acknowledged PROPERTIES LABELS wiring TIMEOUT 240 ENVIRONMENT "AVF_DOMAIN_ID=67")

# The EMG MVC calibration when sim-operator cannot have heard vfctl's command (issue 15):
# intent-estimator's latched prompt makes the simulated surgeon contract for its window.
# robot_state_clock: the simulation's clock for sim-operator (lockstep on its hand wrench).
add_executable(robot_state_clock robot_state_clock.cpp)
target_link_libraries(robot_state_clock PRIVATE avf_dds avf_warnings)
add_test(NAME emg_calibration_prompt
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/emg_calibration_prompt_test.sh $<TARGET_FILE_DIR:avf-vfctl> ${PROJECT_SOURCE_DIR})
set_tests_properties(emg_calibration_prompt PROPERTIES LABELS wiring TIMEOUT 180 ENVIRONMENT "AVF_DOMAIN_ID=90")

# DDS Security (docs/security.md): a program without a certificate, with another lab's
# CA, with an expired certificate or with an identity not entitled to the topic cannot
# move the robot; an eavesdropper finds no subject data in the clear; a secured service
# without its files refuses to start and says which are missing.
add_executable(dds_probe dds_probe.cpp)
target_link_libraries(dds_probe PRIVATE avf_dds nlohmann_json::nlohmann_json avf_warnings)
add_test(NAME dds_security
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/dds_security_test.sh $<TARGET_FILE:avf-robot-driver> $<TARGET_FILE:avf-vfctl>
          $<TARGET_FILE:dds_probe> ${PROJECT_SOURCE_DIR})
set_tests_properties(dds_security PROPERTIES LABELS wiring TIMEOUT 240 ENVIRONMENT "AVF_DOMAIN_ID=97")
