avf_service(robot-driver main.cpp)
