avf_service(sim-operator main.cpp)
