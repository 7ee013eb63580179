avf_service(fixture-controller main.cpp)
