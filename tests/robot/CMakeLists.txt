# Tests of common/robot (avf_robot): model, controller, null-space projector, force observer,
# safety, simulation, the driver tick and robot-driver's input rules.
if(AVF_LIBRARY_UNIT_TESTS)  # off where a sanitizer tree runs them (CMakeLists.txt)
  add_executable(avf_robot_tests
    test_urdf_chain.cpp
    test_robot_model.cpp
    test_hierarchical_controller.cpp
    test_force_estimator.cpp
    test_safety_stage.cpp
    test_sim_plant.cpp
    test_driver.cpp
    test_null_space.cpp
    test_tick_inputs.cpp
    test_responder_presence.cpp
    test_pedal_gate.cpp
    test_hand_wrench_hold.cpp
    test_sim_reset_request.cpp
    test_mode_signal.cpp
    test_force_budget.cpp
    test_input_drop.cpp)
  target_link_libraries(avf_robot_tests PRIVATE avf_robot GTest::gtest_main avf_warnings)
  target_compile_definitions(avf_robot_tests PRIVATE
    AVF_ROBOT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    AVF_FUZZ_CRASHES="${PROJECT_SOURCE_DIR}/tests/fuzz/crashes"
    AVF_ROBOT_URDF="${PROJECT_SOURCE_DIR}/configs/robot/miro_like.urdf")
  gtest_discover_tests(avf_robot_tests PROPERTIES LABELS unit)
endif()

# The update path allocates nothing: replaces the global operator new and malloc, so an
# executable of its own.
add_executable(avf_robot_alloc_tests test_robot_alloc.cpp)
target_link_libraries(avf_robot_alloc_tests PRIVATE avf_robot GTest::gtest_main avf_warnings)
target_compile_definitions(avf_robot_alloc_tests PRIVATE
  AVF_ROBOT_URDF="${PROJECT_SOURCE_DIR}/configs/robot/miro_like.urdf")
gtest_discover_tests(avf_robot_alloc_tests PROPERTIES LABELS unit)

# Benchmark (not a test): controller cycle and one simulation step.
find_package(benchmark REQUIRED)
add_executable(bench_robot bench_robot.cpp)
target_link_libraries(bench_robot PRIVATE avf_robot benchmark::benchmark avf_warnings)
target_compile_definitions(bench_robot PRIVATE
  AVF_ROBOT_URDF="${PROJECT_SOURCE_DIR}/configs/robot/miro_like.urdf")

