avf_service(intent-estimator main.cpp)
target_link_libraries(avf-intent-estimator PRIVATE avf_emg)
