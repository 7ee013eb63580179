# libFuzzer targets (issue 15), one per file, built only with -DAVF_FUZZ=ON by clang in a
# build directory of their own (fuzz_flags.cmake sets the instrumentation and the
# sanitizers for everything there). deploy/run-fuzz.sh configures, builds and runs them
# on corpus/<target>/; docs/reliability.md ("Fuzzing") lists them and the measured runs.
#
#   fuzz_myo_link      MyoLink::feed: the bytes of the BLED112 serial port
#   fuzz_config        a service's configuration: read_json_file + its declared sections
#   fuzz_path_json     Path::from_json: the path file
#   fuzz_path_library  path::Library: the library directory's index (path file, active.json)
#   fuzz_csv           csv::read, the replay trajectory, demonstrations, EMG recordings
#   fuzz_urdf          RobotModel::configure: the URDF, to the physical checks
#   fuzz_launch_file   avf-supervisor's launch files (parse_launch_text)
#   fuzz_topic_json    vfctl pub: dds::from_json for every topic, then the type support

set(AVF_FUZZ_TARGETS)

# Debian's Fast CDR 1.0 headers compare a uint8_t with an enum where C++20 also finds
# Fast DDS's reversed ReturnCode_t operator==: GCC takes it with a warning, clang refuses
# it as ambiguous. The generated code is C++11, so clang compiles it as C++17 here; our
# own code stays C++20.
set_target_properties(avf_msgs PROPERTIES CXX_STANDARD 17)

# avf_fuzz_target(NAME [SOURCES extra...] LIBS libs...): NAME.cpp with libFuzzer's main.
function(avf_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${F_LIBS} avf_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(AVF_FUZZ_TARGETS ${AVF_FUZZ_TARGETS} ${name} PARENT_SCOPE)
endfunction()

# The message types and their JSON conversion are header-only over avf_msgs: the targets
# that need only them do not build the rest of avf_dds (participant, service runtime).
add_library(avf_fuzz_msgs INTERFACE)
target_include_directories(avf_fuzz_msgs INTERFACE ${PROJECT_SOURCE_DIR}/common/dds/include)
target_link_libraries(avf_fuzz_msgs INTERFACE avf_msgs avf_core nlohmann_json::nlohmann_json)

avf_fuzz_target(fuzz_myo_link LIBS avf_emg)
avf_fuzz_target(fuzz_config LIBS avf_dds avf_fixture avf_robot avf_sim avf_emg)
avf_fuzz_target(fuzz_path_json LIBS avf_path)
avf_fuzz_target(fuzz_path_library LIBS avf_path)
avf_fuzz_target(fuzz_csv LIBS avf_core avf_path avf_emg)
avf_fuzz_target(fuzz_urdf LIBS avf_robot)
# The launch-file parser alone, not the whole supervisor library.
avf_fuzz_target(fuzz_launch_file
  SOURCES ${PROJECT_SOURCE_DIR}/deploy/supervisor/launch_file.cpp
  LIBS avf_core nlohmann_json::nlohmann_json)
target_include_directories(fuzz_launch_file PRIVATE ${PROJECT_SOURCE_DIR}/deploy/supervisor)
avf_fuzz_target(fuzz_topic_json LIBS avf_fuzz_msgs)

# Writes the generated seeds (make_corpus.sh runs it); an ordinary program.
add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE avf_emg avf_path avf_fuzz_msgs avf_warnings)

# `cmake --build build-fuzz --target avf_fuzz` builds every target and nothing else.
add_custom_target(avf_fuzz DEPENDS ${AVF_FUZZ_TARGETS})
