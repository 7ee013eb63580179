# Tests of common/sim (avf_sim, the simulated surgeon and its trial runner) and of
# avf-sim-operator (issue 7).
# The in-process closed loop: surgeon + avf::robot::Driver + SimPlant (+ VirtualFixture).
add_executable(avf_sim_closed_loop_tests test_surgeon_closed_loop.cpp)
target_link_libraries(avf_sim_closed_loop_tests PRIVATE avf_sim avf_robot avf_fixture avf_logger GTest::gtest_main avf_warnings)
target_compile_definitions(avf_sim_closed_loop_tests PRIVATE AVF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AVF_ROBOT_URDF="${PROJECT_SOURCE_DIR}/configs/robot/miro_like.urdf")
gtest_discover_tests(avf_sim_closed_loop_tests PROPERTIES LABELS unit TIMEOUT 900)

# The model and its parts on their own: one file per unit (the surgeon composed, its
# plan, motion, noise, perception and muscles, the trial runner, sim-operator's
# configuration) and the allocation count of the 1 kHz path (test_sim_alloc.cpp, the
# only file here that includes tests/support/alloc_counter.hpp).
add_executable(avf_sim_tests test_surgeon.cpp test_plan.cpp test_motion.cpp test_noise.cpp
  test_perception.cpp test_muscle.cpp test_trial_runner.cpp test_operator_params.cpp test_sim_alloc.cpp)
target_link_libraries(avf_sim_tests PRIVATE avf_sim GTest::gtest_main avf_warnings)
target_compile_definitions(avf_sim_tests PRIVATE AVF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(avf_sim_tests PROPERTIES LABELS unit)

# Several seeds, free vs fixture, printed (a harness, not a test).
add_executable(avf_sim_study sim_study.cpp)
target_link_libraries(avf_sim_study PRIVATE avf_sim avf_robot avf_fixture avf_logger avf_warnings)
target_compile_definitions(avf_sim_study PRIVATE AVF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AVF_ROBOT_URDF="${PROJECT_SOURCE_DIR}/configs/robot/miro_like.urdf")
