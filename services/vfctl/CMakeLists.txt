# vfctl: one file per command group over CLI11 (Debian's libcli11-dev, header-only).
find_package(CLI11 CONFIG REQUIRED)
avf_service(vfctl main.cpp console.cpp status.cpp echo_pub.cpp path.cpp emg.cpp fixture.cpp
            session.cpp export.cpp offline.cpp)
target_link_libraries(avf-vfctl PRIVATE avf_emg avf_fixture avf_path avf_logger CLI11::CLI11)
set_target_properties(avf-vfctl PROPERTIES OUTPUT_NAME vfctl)
# Where vfctl looks for the QoS profiles when FASTDDS_DEFAULT_PROFILES_FILE is unset:
# the installed copy, then the source tree (a developer running from the build tree).
# `fixture replay` finds the intent-estimator's configuration (its clutch) the same way.
target_compile_definitions(avf-vfctl PRIVATE
  AVF_DEFAULT_QOS_FILES="${AVF_CONFIG_INSTALL_DIR}/qos/avf_qos.xml:${AVF_DATA_INSTALL_DIR}/configs/qos/avf_qos.xml:${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml"
  AVF_DEFAULT_ESTIMATOR_CONFIGS="${AVF_CONFIG_INSTALL_DIR}/intent-estimator.json:${AVF_DATA_INSTALL_DIR}/configs/intent-estimator.json:${PROJECT_SOURCE_DIR}/configs/intent-estimator.json"
  # Where `vfctl export ID` looks for session databases (experiment-logger's default
  # logger.database_dir, ../var/sessions from the configuration directory).
  AVF_DEFAULT_SESSIONS_DIRS="${PROJECT_SOURCE_DIR}/var/sessions:/var/lib/avf/sessions")
