# avf_logger: the experiment-logger's core (issue 7): SQLite session databases, the
# bounded row queue, the batch writer thread, the sequence-gap counter, trial metrics and
# the CSV export. A pure core: no DDS (the service flattens messages into Rows).
find_package(SQLite3 REQUIRED)

add_library(avf_logger STATIC
  src/sqlite.cpp
  src/record_queue.cpp
  src/sequence_tracker.cpp
  src/session_database.cpp
  src/session_logger.cpp
  src/metrics.cpp
  src/csv_export.cpp)
target_include_directories(avf_logger PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(avf_logger PUBLIC avf_core SQLite::SQLite3 Threads::Threads
  PRIVATE avf_warnings)
set_target_properties(avf_logger PROPERTIES POSITION_INDEPENDENT_CODE ON)
