# The test suite, one folder per library (tests/<lib>/ for common/<lib>/), plus
#   wiring/  real processes over real DDS, one service or a few at a time
#   lab/     the whole simulated lab (every process, the simulated surgeon)
#   docs/    documentation that must agree with the code
#   deploy/  the supervisor and the systemd units
#   support/ helpers shared by several folders (the allocation counter)
# Labels: unit, wiring, deploy, docs. docs/testing.md says how to run a part.
find_package(GTest REQUIRED)
include(GoogleTest)
if(AVF_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(core)
add_subdirectory(path)
add_subdirectory(fixture)
add_subdirectory(robot)
add_subdirectory(emg)
add_subdirectory(logger)
add_subdirectory(sim)
add_subdirectory(dds)
add_subdirectory(deploy)
add_subdirectory(wiring)
add_subdirectory(lab)
add_subdirectory(docs)
