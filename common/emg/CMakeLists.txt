# avf_emg: the EMG chain without DDS (paper Sec. III-A/B): signal processing, calibration,
# the clutch decision (shared with `vfctl fixture replay`), recordings and offline
# processing, the EMG sources (replay, synthetic) and the Myo armband's BLED112/BGAPI
# protocol with its connection state machine. The services myo-bridge and
# intent-estimator are shells around it.
avf_lib(emg
  SOURCES src/emg_processor.cpp src/clutch_decision.cpp src/calibration.cpp src/emg_recording.cpp
          src/offline.cpp src/replay_source.cpp src/synthetic_source.cpp src/bgapi.cpp src/myo_link.cpp
          src/serial_port.cpp src/myo_serial_source.cpp src/emg_bridge.cpp
          src/calibration_session.cpp
  PUBLIC avf_core)
