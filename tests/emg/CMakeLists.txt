# Unit tests of common/emg (avf_emg): one file per unit.
if(AVF_LIBRARY_UNIT_TESTS)  # off where a sanitizer tree runs them (CMakeLists.txt)
  add_executable(avf_emg_tests
    test_emg_processor.cpp
    test_clutch_decision.cpp
    test_calibration.cpp
    test_emg_recording.cpp
    test_emg_real_data.cpp
    test_emg_sources.cpp
    test_bgapi.cpp
    test_myo_link.cpp
    test_emg_bridge.cpp
    test_calibration_session.cpp)
  target_link_libraries(avf_emg_tests PRIVATE avf_emg GTest::gtest_main avf_warnings)
  target_compile_definitions(avf_emg_tests PRIVATE
    AVF_EMG_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(avf_emg_tests PROPERTIES LABELS unit)
endif()

# update() of the processor and the sources allocate nothing: replaces operator new and
# malloc, so it is an executable of its own (as tests/path/test_path_alloc.cpp).
add_executable(avf_emg_alloc_tests test_emg_alloc.cpp)
target_link_libraries(avf_emg_alloc_tests PRIVATE avf_emg GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_emg_alloc_tests PROPERTIES LABELS unit)

# The serial transport and the myo source against an emulated BLED112 + Myo on a
# pseudo-terminal (bled112_emulator.*): real termios, real threads, the recording's
# samples bit-exact; reconnection, dropped notifications and an unplugged dongle.
add_library(avf_bled112_emulator STATIC bled112_emulator.cpp)
target_link_libraries(avf_bled112_emulator PUBLIC avf_emg PRIVATE avf_warnings)
add_executable(avf_emg_serial_tests test_serial_port.cpp test_myo_serial_source.cpp)
target_link_libraries(avf_emg_serial_tests PRIVATE avf_bled112_emulator avf_emg GTest::gtest_main avf_warnings)
target_compile_definitions(avf_emg_serial_tests PRIVATE AVF_EMG_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(avf_emg_serial_tests PROPERTIES LABELS unit TIMEOUT 120)

# The emulator as a program, for avf-myo-bridge as a process (tests/wiring/myo_bridge_pty_test.sh).
add_executable(avf_bled112_emulator_main bled112_emulator_main.cpp)
set_target_properties(avf_bled112_emulator_main PROPERTIES OUTPUT_NAME avf-bled112-emulator)
target_link_libraries(avf_bled112_emulator_main PRIVATE avf_bled112_emulator avf_emg avf_warnings)

# Latency benchmark through the real processes (prints figures; docs/emg.md, "Latency").
if(AVF_BUILD_BENCHMARKS)
  add_executable(bench_emg_latency bench_emg_latency.cpp)
  target_link_libraries(bench_emg_latency PRIVATE avf_dds avf_warnings)
  target_compile_definitions(bench_emg_latency PRIVATE
    AVF_QOS_FILE="${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml")
  add_dependencies(bench_emg_latency avf-myo-bridge avf-intent-estimator)
endif()
