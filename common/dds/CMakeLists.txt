# avf_dds: the DDS side of every service: the participant, typed writers and readers, the
# service runtime (heartbeat, watchdog, shutdown), the topic table, the per-topic
# converters between IDL structs and the cores' types, and message <-> row reflection
# for experiment-logger.
avf_lib(dds
  SOURCES src/participant.cpp src/ports.cpp src/security.cpp src/service.cpp src/path_msg.cpp src/fixture_msg.cpp src/session_msg.cpp src/emg_msg.cpp
          src/command_responder.cpp
  PUBLIC avf_fixture avf_path avf_logger avf_emg avf_core avf_msgs spdlog::spdlog PkgConfig::SYSTEMD Threads::Threads)
# libcrypto: security.cpp checks a certificate's dates and CA before the participant.
target_link_libraries(avf_dds PRIVATE OpenSSL::Crypto)
