# avf_logger: the experiment-logger's core (issue 7): SQLite session databases, the
# bounded row queue, the batch writer thread, the sequence-gap counter, trial metrics and
# the CSV export. A pure core: no DDS (avf_dds flattens messages into Rows).
find_package(SQLite3 REQUIRED)

avf_lib(logger
  SOURCES src/sqlite.cpp src/record_queue.cpp src/sequence_tracker.cpp src/session_database.cpp
          src/session_logger.cpp src/metrics.cpp src/csv_export.cpp
          src/trial_reference.cpp src/session_control.cpp
  PUBLIC avf_path avf_core SQLite::SQLite3 Threads::Threads)
