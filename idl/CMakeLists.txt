# The DDS message set: fastddsgen turns idl/*.idl into C++ in the build tree at build
# time (never committed), with TypeObjects so external tools can discover the types.

find_program(FASTDDSGEN fastddsgen REQUIRED)

set(AVF_IDL_FILES Common Robot Fixture Path Emg Session System Sim)
set(AVF_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/avf_msgs/avf/msg)
file(MAKE_DIRECTORY ${AVF_IDL_OUT})

set(_idl_sources)
set(_generated)
foreach(name IN LISTS AVF_IDL_FILES)
  list(APPEND _idl_sources ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
  foreach(suffix .cxx .h PubSubTypes.cxx PubSubTypes.h TypeObject.cxx TypeObject.h)
    list(APPEND _generated ${AVF_IDL_OUT}/${name}${suffix})
  endforeach()
endforeach()

add_custom_command(
  OUTPUT ${_generated}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${AVF_IDL_OUT}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${AVF_IDL_OUT}
  COMMAND ${FASTDDSGEN} -typeobject -replace -I ${CMAKE_CURRENT_SOURCE_DIR}
          -d ${AVF_IDL_OUT} ${_idl_sources} > ${CMAKE_CURRENT_BINARY_DIR}/fastddsgen.log
  DEPENDS ${_idl_sources}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "fastddsgen: generating the DDS types from idl/"
  VERBATIM)

set(_generated_sources ${_generated})
list(FILTER _generated_sources INCLUDE REGEX "\\.cxx$")
add_library(avf_msgs STATIC ${_generated_sources})
# Generated code includes its siblings by bare name, our code uses <avf/msg/X.h>.
target_include_directories(avf_msgs SYSTEM PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/avf_msgs>
  $<BUILD_INTERFACE:${AVF_IDL_OUT}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(avf_msgs PUBLIC fastrtps fastcdr)
set_target_properties(avf_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

install(FILES ${_idl_sources} DESTINATION ${CMAKE_INSTALL_DATADIR}/avf/idl)

# For external tools (tests/wiring/external) that compile the same IDL with another vendor.
set(AVF_IDL_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "IDL source directory")
