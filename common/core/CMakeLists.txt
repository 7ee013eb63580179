# avf_core: what every library and service builds on: the configuration system, the
# periodic loop, the real-time hand-offs (Mailbox, Latest) and the CSV reader. No DDS.
avf_lib(core
  SOURCES src/config.cpp src/periodic_loop.cpp src/csv.cpp src/escape.cpp src/resource_check.cpp src/utf8.cpp
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)
