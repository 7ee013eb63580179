avf_service(experiment-logger main.cpp)
