avf_service(robot-driver main.cpp)
target_link_libraries(avf-robot-driver PRIVATE avf_robot)
