# avf_robot: URDF -> KDL model, the hierarchical impedance controller, the interaction-
# force observer, the safety stage, the simulation plant, the driver tick and the rules
# robot-driver applies to its inputs (tick inputs, pedal, hand wrench, sim reset, mode
# hand-off, configuration). A pure core: no DDS.
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)

avf_lib(robot
  SOURCES src/urdf_chain.cpp src/robot_model.cpp src/hierarchical_controller.cpp
          src/force_estimator.cpp src/safety_stage.cpp src/sim_plant.cpp src/driver.cpp
          src/tick_inputs.cpp src/pedal_gate.cpp src/hand_wrench_hold.cpp src/sim_reset_request.cpp
          src/service_params.cpp src/force_budget.cpp src/responder_presence.cpp src/input_drop.cpp
  PUBLIC avf_core ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES})
# KDL's and urdfdom's headers appear in our public headers (chain, JointInfo).
target_include_directories(avf_robot SYSTEM PUBLIC ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
