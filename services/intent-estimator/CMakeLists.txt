avf_service(intent-estimator main.cpp)
