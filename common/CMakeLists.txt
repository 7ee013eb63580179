# avf_core: configuration, loop timing, the math (no DDS in here).
add_library(avf_core STATIC
  src/core/config.cpp
  src/core/periodic_loop.cpp)
target_include_directories(avf_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(avf_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE avf_warnings)
set_target_properties(avf_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# avf_dds: the DDS side of the shell (participant, typed writers/readers, message JSON,
# the service runtime with heartbeat, watchdog and shutdown).
add_library(avf_dds STATIC
  src/dds/participant.cpp
  src/dds/service.cpp)
target_include_directories(avf_dds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(avf_dds PUBLIC avf_core avf_msgs spdlog::spdlog PkgConfig::SYSTEMD
  Threads::Threads PRIVATE avf_warnings)
set_target_properties(avf_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)
