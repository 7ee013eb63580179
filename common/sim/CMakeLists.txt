# avf_sim: the simulated surgeon of sim-operator (issue 7): hand impedance, tremor, drift,
# skill, the task plans of Tasks 1-3 and the muscle drive. A pure core: no DDS.
add_library(avf_sim STATIC src/surgeon.cpp)
target_include_directories(avf_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(avf_sim PUBLIC avf_core PRIVATE avf_warnings)
set_target_properties(avf_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
