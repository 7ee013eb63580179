# Deployment: avf-supervisor (machines without systemd) and the systemd units of the lab.
# docs/supervision.md describes both.

# --- avf-supervisor -------------------------------------------------------------------

# The supervisor's logic as a library, so tests/deploy can test its units directly.
add_library(avf_supervisor_core STATIC
  supervisor/launch_file.cpp
  supervisor/restart_backoff.cpp
  supervisor/status_file.cpp
  supervisor/line_prefixer.cpp
  supervisor/child_process.cpp
  supervisor/supervisor.cpp)
target_include_directories(avf_supervisor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/supervisor)
target_link_libraries(avf_supervisor_core
  PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE avf_core avf_warnings)  # avf_core: escaped() for input quoted in a problem

add_executable(avf-supervisor supervisor/main.cpp)
target_link_libraries(avf-supervisor PRIVATE avf_supervisor_core avf_warnings)
target_compile_definitions(avf-supervisor PRIVATE
  AVF_DEFAULT_CONFIG_DIR="${AVF_CONFIG_INSTALL_DIR}")
# The supervisor looks up bare executable names in its own directory first, so in the
# build tree it must sit with the service binaries:
#   build/bin/avf-supervisor --launch configs/launch/sim.json --config-dir configs
# runs the freshly built services without any --bin-dir. The top level puts every
# executable into CMAKE_RUNTIME_OUTPUT_DIRECTORY (build/bin); without that, the
# supervisor goes into build/deploy/bin with links to the service binaries beside it.
if(CMAKE_RUNTIME_OUTPUT_DIRECTORY)
  set(AVF_BUILD_BIN_DIR ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set(_link_services OFF)
else()
  set(AVF_BUILD_BIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/bin)
  set_target_properties(avf-supervisor PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${AVF_BUILD_BIN_DIR})
  set(_link_services ON)
endif()
install(TARGETS avf-supervisor RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Every service, in start order (the order of the launch files and of the units' After=).
set(AVF_SYSTEMD_SERVICES
  experiment-logger robot-driver path-server myo-bridge intent-estimator fixture-controller
  sim-operator
  CACHE INTERNAL "Services with a systemd unit")

if(_link_services)
  set(_links)
  set(_link_deps)
  foreach(svc IN LISTS AVF_SYSTEMD_SERVICES)
    if(TARGET avf-${svc})
      list(APPEND _links COMMAND ${CMAKE_COMMAND} -E create_symlink
           $<TARGET_FILE:avf-${svc}> ${AVF_BUILD_BIN_DIR}/avf-${svc})
      list(APPEND _link_deps avf-${svc})
    endif()
  endforeach()
  if(_links)
    add_custom_target(avf-supervisor-bin-links ALL
      COMMAND ${CMAKE_COMMAND} -E make_directory ${AVF_BUILD_BIN_DIR}
      ${_links}
      COMMENT "Linking the service binaries into ${AVF_BUILD_BIN_DIR}"
      VERBATIM)
    add_dependencies(avf-supervisor-bin-links ${_link_deps})
  endif()
endif()

# --- systemd units --------------------------------------------------------------------

set(AVF_SYSTEMD_TEMPLATE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/systemd
  CACHE INTERNAL "Where the unit templates (*.in) are")
set(AVF_SERVICE_USER "" CACHE STRING
  "User the systemd units run the services as (empty: root)")
find_program(AVF_FASTDDS_TOOL fastdds
  DOC "Fast DDS command-line tool; the units run `fastdds shm clean` after a service stops")

# avf_configure_systemd_units(OUTPUT_DIR <dir> [EXECUTABLES <svc> <path> ...])
# Configures every unit template into <dir>. EXECUTABLES replaces the installed binary in
# the ExecStart= of the named services (the path may be a generator expression such as
# $<TARGET_FILE:avf-robot-driver>): tests/deploy uses it to verify the units against the
# build tree's binaries with systemd-analyze.
function(avf_configure_systemd_units)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "OUTPUT_DIR" "EXECUTABLES")
  if(NOT arg_OUTPUT_DIR)
    message(FATAL_ERROR "avf_configure_systemd_units: OUTPUT_DIR is required")
  endif()

  # Lines substituted into every unit.
  if(AVF_SERVICE_USER)
    set(AVF_UNIT_USER "User=${AVF_SERVICE_USER}")
  else()
    set(AVF_UNIT_USER "# Runs as root; configure with -DAVF_SERVICE_USER=NAME for another user.")
  endif()
  if(AVF_FASTDDS_TOOL)
    # '-': a failed clean never marks the service failed.
    set(AVF_UNIT_SHM_CLEAN "ExecStopPost=-${AVF_FASTDDS_TOOL} shm clean")
  else()
    set(AVF_UNIT_SHM_CLEAN "# fastdds was not found at configure time: no `fastdds shm clean` after a stop.")
  endif()

  file(GLOB templates ${AVF_SYSTEMD_TEMPLATE_DIR}/*.in)
  foreach(template IN LISTS templates)
    get_filename_component(unit ${template} NAME_WLE)
    set(source ${template})
    set(needs_generate OFF)
    set(overrides ${arg_EXECUTABLES})
    while(overrides)
      list(POP_FRONT overrides svc path)
      if(unit STREQUAL "avf-${svc}.service")
        file(READ ${template} text)
        string(REPLACE "@CMAKE_INSTALL_FULL_BINDIR@/avf-${svc} " "${path} " text "${text}")
        set(source ${arg_OUTPUT_DIR}/.templates/${unit}.in)
        file(WRITE ${source} "${text}")
        set(needs_generate ON)
      endif()
    endwhile()
    if(needs_generate)
      configure_file(${source} ${arg_OUTPUT_DIR}/.configured/${unit} @ONLY)
      file(GENERATE OUTPUT ${arg_OUTPUT_DIR}/${unit} INPUT ${arg_OUTPUT_DIR}/.configured/${unit})
    else()
      configure_file(${source} ${arg_OUTPUT_DIR}/${unit} @ONLY)
    endif()
  endforeach()
endfunction()

set(AVF_SYSTEMD_UNIT_DIR ${CMAKE_CURRENT_BINARY_DIR}/systemd
  CACHE INTERNAL "The configured systemd units, as installed")
avf_configure_systemd_units(OUTPUT_DIR ${AVF_SYSTEMD_UNIT_DIR})
set(_units avf.target)
foreach(svc IN LISTS AVF_SYSTEMD_SERVICES)
  list(APPEND _units avf-${svc}.service)
endforeach()
list(TRANSFORM _units PREPEND ${AVF_SYSTEMD_UNIT_DIR}/)
# ${CMAKE_INSTALL_PREFIX}/lib/systemd/system: /usr/local/lib/systemd/system is on
# systemd's unit path, and the package manager owns /lib/systemd/system. Written relative
# (which CMake resolves against the prefix) so `cmake --install --prefix` relocates it.
install(FILES ${_units} DESTINATION lib/systemd/system)
