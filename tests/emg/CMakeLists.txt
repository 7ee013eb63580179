# Unit tests of common/emg (avf_emg): one file per unit.
add_executable(avf_emg_tests
  test_emg_processor.cpp
  test_calibration.cpp
  test_emg_recording.cpp
  test_emg_real_data.cpp
  test_emg_sources.cpp
  test_bgapi.cpp
  test_myo_link.cpp)
target_link_libraries(avf_emg_tests PRIVATE avf_emg GTest::gtest_main avf_warnings)
target_compile_definitions(avf_emg_tests PRIVATE
  AVF_EMG_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(avf_emg_tests PROPERTIES LABELS unit)

# update() of the processor and the sources allocate nothing: replaces operator new and
# malloc, so it is an executable of its own (as tests/test_path_alloc.cpp).
add_executable(avf_emg_alloc_tests test_emg_alloc.cpp)
target_link_libraries(avf_emg_alloc_tests PRIVATE avf_emg GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_emg_alloc_tests PROPERTIES LABELS unit)
