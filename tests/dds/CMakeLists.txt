# Tests of common/dds (avf_dds) that need no second process: message fields and JSON, the
# per-topic converters.
add_executable(avf_dds_tests test_fields.cpp test_session_msg.cpp test_path_msg.cpp test_command_responder.cpp
               test_security.cpp test_ports.cpp)
target_link_libraries(avf_dds_tests PRIVATE avf_dds OpenSSL::Crypto GTest::gtest_main avf_warnings)
gtest_discover_tests(avf_dds_tests PROPERTIES LABELS unit)
target_compile_definitions(avf_dds_tests PRIVATE AVF_QOS_FILE="${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml")
