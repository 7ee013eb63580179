avf_service(sim-operator main.cpp)
target_link_libraries(avf-sim-operator PRIVATE avf_sim)
