avf_service(vfctl main.cpp offline.cpp export.cpp)
target_link_libraries(avf-vfctl PRIVATE avf_emg avf_logger)
set_target_properties(avf-vfctl PROPERTIES OUTPUT_NAME vfctl)
# Where vfctl looks for the QoS profiles when FASTDDS_DEFAULT_PROFILES_FILE is unset:
# the installed copy, then the source tree (a developer running from the build tree).
target_compile_definitions(avf-vfctl PRIVATE
  AVF_DEFAULT_QOS_FILES="${AVF_CONFIG_INSTALL_DIR}/qos/avf_qos.xml:${AVF_DATA_INSTALL_DIR}/configs/qos/avf_qos.xml:${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml"
  # Where `vfctl export ID` looks for session databases (experiment-logger's default
  # logger.database_dir, ../var/sessions from the configuration directory).
  AVF_DEFAULT_SESSIONS_DIRS="${PROJECT_SOURCE_DIR}/var/sessions:/var/lib/avf/sessions")
