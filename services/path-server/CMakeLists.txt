avf_service(path-server main.cpp)
