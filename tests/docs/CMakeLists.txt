# Documentation that must agree with the code.
add_test(NAME docs_topics_table
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docs_topics_test.sh $<TARGET_FILE:avf-vfctl>
          ${PROJECT_SOURCE_DIR}/docs/topics.md)
add_test(NAME docs_configuration_up_to_date
  COMMAND bash -c "${PROJECT_SOURCE_DIR}/deploy/gen-config-docs.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/configuration.md && diff -u ${PROJECT_SOURCE_DIR}/docs/configuration.md ${CMAKE_CURRENT_BINARY_DIR}/configuration.md && echo '1 passed, 0 failed'")
set_tests_properties(docs_topics_table docs_configuration_up_to_date PROPERTIES LABELS docs)
