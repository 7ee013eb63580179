avf_service(myo-bridge main.cpp)
target_link_libraries(avf-myo-bridge PRIVATE avf_emg)
