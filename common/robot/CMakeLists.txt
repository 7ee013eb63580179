# avf_robot: URDF -> KDL model, the hierarchical impedance controller, the interaction-
# force observer, the safety stage and the simulation plant. A pure core: no DDS.
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)

add_library(avf_robot STATIC
  src/urdf_chain.cpp
  src/robot_model.cpp
  src/hierarchical_controller.cpp
  src/force_estimator.cpp
  src/safety_stage.cpp
  src/sim_plant.cpp
  src/driver.cpp)
target_include_directories(avf_robot PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# KDL's and urdfdom's headers appear in our public headers (chain, JointInfo).
target_include_directories(avf_robot SYSTEM PUBLIC ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(avf_robot PUBLIC avf_core ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES}
  PRIVATE avf_warnings)
set_target_properties(avf_robot PROPERTIES POSITION_INDEPENDENT_CODE ON)
