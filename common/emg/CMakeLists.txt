# avf_emg: the EMG chain without DDS (paper Sec. III-A/B): signal processing, calibration,
# clutch decision, recordings and offline processing, the EMG sources (replay,
# synthetic) and the Myo armband's BLED112/BGAPI protocol with its connection state
# machine. The services myo-bridge and intent-estimator are shells around it.
add_library(avf_emg STATIC
  src/emg_processor.cpp
  src/calibration.cpp
  src/emg_recording.cpp
  src/offline.cpp
  src/replay_source.cpp
  src/synthetic_source.cpp
  src/bgapi.cpp
  src/myo_link.cpp
  src/serial_port.cpp
  src/myo_serial_source.cpp)
target_include_directories(avf_emg PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(avf_emg PUBLIC avf_core PRIVATE avf_warnings)
set_target_properties(avf_emg PROPERTIES POSITION_INDEPENDENT_CODE ON)
