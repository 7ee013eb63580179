# avf_core: configuration, loop timing, the math (no DDS in here).
add_library(avf_core STATIC
  src/core/config.cpp
  src/core/periodic_loop.cpp
  src/core/path.cpp
  src/core/path_bspline.cpp
  src/core/path_fit.cpp
  src/core/path_json.cpp
  src/core/corridor.cpp
  src/core/virtual_fixture.cpp
  src/core/csv.cpp
  src/core/library.cpp
  src/core/recorder.cpp
  src/core/tasks.cpp)
target_include_directories(avf_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(avf_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE avf_warnings)
set_target_properties(avf_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# avf_dds: the DDS side of the shell (participant, typed writers/readers, message JSON,
# the service runtime with heartbeat, watchdog and shutdown).
add_library(avf_dds STATIC
  src/dds/participant.cpp
  src/dds/service.cpp
  src/dds/path_msg.cpp)
target_include_directories(avf_dds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(avf_dds PUBLIC avf_core avf_msgs spdlog::spdlog PkgConfig::SYSTEMD
  Threads::Threads PRIVATE avf_warnings)
set_target_properties(avf_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Libraries with their own folders (each a pure core, no DDS).
add_subdirectory(robot)   # avf_robot: URDF -> KDL model, hierarchical controller, simulation plant
add_subdirectory(emg)     # avf_emg: EMG processing, calibration, clutch decision, Myo/BLED112 protocol
add_subdirectory(logger)  # avf_logger: session databases, batch writer, gap counter, trial metrics
add_subdirectory(sim)     # avf_sim: the simulated surgeon (hand impedance, tremor, drift, Tasks 1-3, muscle drive)
