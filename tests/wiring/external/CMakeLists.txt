# An external tool built with another DDS vendor: cyclone_listener subscribes with Eclipse
# Cyclone DDS 0.10 to topics our Fast DDS services publish, using C types that Cyclone's
# idlc generates here from the same idl/*.idl. The test external_cyclone_subscriber runs it
# against avf-robot-driver. docs/external-tools.md explains the settings.

# Debian: cyclonedds-dev ships CycloneDDSConfig.cmake (package name "CycloneDDS"),
# cyclonedds-tools ships idlc; the Debian package exports no CycloneDDS::idlc target.
find_package(CycloneDDS 0.10 CONFIG REQUIRED)
find_program(AVF_CYCLONE_IDLC idlc REQUIRED)

if(NOT DEFINED AVF_IDL_DIR)
  message(FATAL_ERROR "tests/wiring/external needs AVF_IDL_DIR (set by idl/CMakeLists.txt)")
endif()

# Only the types the listener reads, plus the file they include.
set(_cyclone_idl Common Robot System)
set(_cyclone_out ${CMAKE_CURRENT_BINARY_DIR}/cyclone_types)

set(_cyclone_inputs)
set(_cyclone_outputs)
set(_cyclone_sources)
set(_cyclone_commands)
foreach(name IN LISTS _cyclone_idl)
  list(APPEND _cyclone_inputs ${AVF_IDL_DIR}/${name}.idl)
  list(APPEND _cyclone_outputs ${_cyclone_out}/${name}.c ${_cyclone_out}/${name}.h)
  list(APPEND _cyclone_sources ${_cyclone_out}/${name}.c)
  # -x final: fastddsgen 2.3 gives every type final extensibility and Fast DDS 2.9 writes
  # it as plain CDR (XCDR1). Appendable or mutable types would make Cyclone insist on
  # XCDR2 and the readers would never match (DATA_REPRESENTATION incompatible).
  list(APPEND _cyclone_commands
    COMMAND ${AVF_CYCLONE_IDLC} -x final -I ${AVF_IDL_DIR} -o ${_cyclone_out}
            ${AVF_IDL_DIR}/${name}.idl)
endforeach()

add_custom_command(
  OUTPUT ${_cyclone_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_cyclone_out}
  ${_cyclone_commands}
  DEPENDS ${_cyclone_inputs}
  COMMENT "idlc: generating Cyclone DDS C types from idl/"
  VERBATIM)

# Generated code gets the compiler defaults, like the fastddsgen output in idl/.
add_library(avf_cyclone_types STATIC ${_cyclone_sources})
target_include_directories(avf_cyclone_types SYSTEM PUBLIC ${_cyclone_out})
target_link_libraries(avf_cyclone_types PUBLIC CycloneDDS::ddsc)
set_target_properties(avf_cyclone_types PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)

add_executable(cyclone_listener cyclone_listener.c)
target_link_libraries(cyclone_listener PRIVATE avf_cyclone_types CycloneDDS::ddsc m)
set_target_properties(cyclone_listener PROPERTIES
  C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
# avf_warnings carries C++-only flags; the C equivalents of the project's set.
target_compile_options(cyclone_listener PRIVATE -Wall -Wextra -Wshadow -Wcast-align
  -Wnull-dereference -Wstrict-prototypes -Wmissing-prototypes -Wpedantic)
if(AVF_WERROR)
  target_compile_options(cyclone_listener PRIVATE -Werror)
endif()

# The test needs the real publisher; until services/ defines it the tree still configures.
if(TARGET avf-robot-driver)
  add_test(NAME external_cyclone_subscriber
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_cyclone_test.sh
            $<TARGET_FILE:avf-robot-driver>
            $<TARGET_FILE:cyclone_listener>
            ${PROJECT_SOURCE_DIR}/configs/robot-driver.json
            ${PROJECT_SOURCE_DIR}/configs/qos/avf_qos.xml)
  # TIMEOUT: about 5 s of listening plus start-up and shutdown; the script bounds every
  # process it starts well inside this.
  set_tests_properties(external_cyclone_subscriber PROPERTIES
    LABELS wiring
    TIMEOUT 60)
else()
  message(STATUS "tests/wiring/external: no avf-robot-driver target yet, "
                 "external_cyclone_subscriber not registered")
endif()
