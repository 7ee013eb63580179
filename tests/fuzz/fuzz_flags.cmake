# Included by the top CMakeLists.txt when AVF_FUZZ is ON, before any library is defined:
# every target of this build directory gets libFuzzer's coverage instrumentation and the
# address and undefined-behaviour sanitizers, so the fuzzers see the edges of the
# libraries they exercise and any UB stops them like a crash. tests/fuzz/ adds the
# targets; deploy/run-fuzz.sh configures, builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "AVF_FUZZ needs clang (libFuzzer is part of clang's runtime), "
    "in a build directory of its own: CC=clang CXX=clang++ cmake -S . -B build-fuzz "
    "-DAVF_FUZZ=ON (deploy/run-fuzz.sh does this); this one uses ${CMAKE_CXX_COMPILER_ID}")
endif()
if(AVF_SANITIZE OR AVF_SANITIZE_THREAD)
  message(FATAL_ERROR "AVF_FUZZ brings its own sanitizers: leave AVF_SANITIZE and "
    "AVF_SANITIZE_THREAD off in the fuzz build directory")
endif()
# fuzzer-no-link: instrument without libFuzzer's main (only the fuzz targets link it).
# -fno-sanitize-recover: an undefined-behaviour report ends the run as a crash would.
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
  -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_link_options(-fsanitize=address,undefined)
