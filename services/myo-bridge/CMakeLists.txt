avf_service(myo-bridge main.cpp)
