cmake_minimum_required(VERSION 3.22)
project(adaptive_virtual_fixture VERSION 0.1.0 LANGUAGES C CXX)

# Adaptive anisotropic virtual fixture with an EMG virtual clutch: see docs/.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # Optimised with assertions kept: the 1 kHz path needs speed, the tests need asserts.
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(AVF_WERROR "Treat warnings as errors in the project's own code (CI)" OFF)
option(AVF_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(AVF_SANITIZE_THREAD "Build with the thread sanitizer (deploy/run-tests.sh: the hand-offs and the logger's queue)" OFF)
option(AVF_BUILD_TESTS "Build the test suite" ON)
option(AVF_BUILD_BENCHMARKS "Build the benchmarks" ON)
# The gtest executables of the libraries core, path, fixture, emg, robot and logger.
# deploy/run-tests.sh turns this off in its -Werror tree: its sanitizer tree (clang,
# build-fuzz/) builds and runs the same executables, so they compile once, not twice.
option(AVF_LIBRARY_UNIT_TESTS "Build the libraries' unit-test executables (tests/<lib>/avf_<lib>_tests)" ON)
option(AVF_FUZZ "Build the libFuzzer targets of tests/fuzz (clang, own build directory: deploy/run-fuzz.sh)" OFF)

include(GNUInstallDirs)
# Every executable in one directory, so the supervisor and the scripts find them all
# (build/bin) as they will after installation.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# Warnings for our code only; generated DDS code gets the compiler defaults.
# -Wnull-dereference is left out: GCC 12 reports false positives inside Eigen copies.
# -Wpedantic is left out: Debian's fastcdr 1.0 headers trip a C++20 reversed-operator
# ambiguity that GCC reports as an error under -Wpedantic.
add_library(avf_warnings INTERFACE)
target_compile_options(avf_warnings INTERFACE -Wall -Wextra -Wshadow -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual)
if(AVF_WERROR)
  target_compile_options(avf_warnings INTERFACE -Werror)
endif()
if(AVF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(AVF_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread)
  add_link_options(-fsanitize=thread)
endif()
if(AVF_FUZZ)
  include(tests/fuzz/fuzz_flags.cmake)
endif()

find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# Where installed services find their configuration and data.
set(AVF_CONFIG_INSTALL_DIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/avf)
set(AVF_DATA_INSTALL_DIR ${CMAKE_INSTALL_FULL_DATADIR}/avf)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(deploy)

# What the simulated lab runs, and all deploy/run-sim-lab.sh builds: every service, vfctl
# and the supervisor, without the tests and benchmarks (`cmake --build build --target
# avf-lab`).
add_custom_target(avf-lab)
foreach(svc IN LISTS AVF_SYSTEMD_SERVICES)
  add_dependencies(avf-lab avf-${svc})
endforeach()
add_dependencies(avf-lab avf-vfctl avf-supervisor)
if(TARGET avf-supervisor-bin-links)
  add_dependencies(avf-lab avf-supervisor-bin-links)
endif()

install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/avf/configs)

if(AVF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AVF_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
