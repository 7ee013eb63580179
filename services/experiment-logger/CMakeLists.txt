avf_service(experiment-logger main.cpp)
target_link_libraries(avf-experiment-logger PRIVATE avf_logger)
