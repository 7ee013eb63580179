# The libraries, one folder each: common/<lib>/include/avf/<lib>/ (public headers) and
# common/<lib>/src/ (sources), one static target avf_<lib>, tests in tests/<lib>/.
# Every library but avf_dds is a pure core without DDS. Dependencies run one way:
#   core <- path <- fixture;  core <- robot, emg;  core, path <- logger, sim;
#   dds  <- all of them (the shell the services are built from).
# docs/architecture.md draws it.

# avf_lib(NAME SOURCES... [DEPS ...]): a library of this layout.
function(avf_lib name)
  cmake_parse_arguments(L "" "" "SOURCES;PUBLIC" ${ARGN})
  add_library(avf_${name} STATIC ${L_SOURCES})
  target_include_directories(avf_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(avf_${name} PUBLIC ${L_PUBLIC} PRIVATE avf_warnings)
  set_target_properties(avf_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

add_subdirectory(core)     # avf_core: configuration, periodic loop, mailbox, latest, CSV
add_subdirectory(path)     # avf_path: geometry, B-spline, fit, JSON, library, recorder, tasks
add_subdirectory(fixture)  # avf_fixture: corridor, virtual fixture, clutch (paper Sec. II-B, III-B)
add_subdirectory(robot)    # avf_robot: URDF -> KDL model, hierarchical controller, simulation plant
add_subdirectory(emg)      # avf_emg: EMG processing, calibration, Myo/BLED112 protocol
add_subdirectory(logger)   # avf_logger: session databases, batch writer, gap counter, trial metrics
add_subdirectory(sim)      # avf_sim: the simulated surgeon and its trial runner
add_subdirectory(dds)      # avf_dds: participant, service context, topics, converters, rows
