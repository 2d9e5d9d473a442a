cmake_minimum_required(VERSION 3.22)
project(vsfix VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Vision-guided virtual fixtures: perception, registration, fixtures, servoing")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VSFIX_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VSFIX_BUILD_BENCH "Build the Google Benchmark programs" ON)

# Checking builds (scripts/check.sh; their own build directories): every vsfix
# target compiled with the sanitizers, and the libFuzzer harnesses of fuzz/ (clang only).
set(VSFIX_SANITIZE "" CACHE STRING "Sanitizers for every vsfix target, e.g. address,undefined")
option(VSFIX_BUILD_FUZZERS "Build the libFuzzer harnesses of fuzz/ (clang)" OFF)
if(VSFIX_SANITIZE)
  add_compile_options(-fsanitize=${VSFIX_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${VSFIX_SANITIZE})
endif()
if(VSFIX_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VSFIX_BUILD_FUZZERS needs clang (libFuzzer); configure with CMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation in every library, so the fuzzers see the code they reach.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_program(VSFIX_CCACHE ccache)
if(VSFIX_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${VSFIX_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(VsfixDependencies)   # every third-party package, found in one place
include(VsfixModule)         # vsfix_add_module()
# Some package configs (PCL's) set CMAKE_CXX_STANDARD themselves; ours wins.
set(CMAKE_CXX_STANDARD 20)

# Modules, bottom to top (DESIGN.md section 1). Each links only what it may include.
add_subdirectory(core)
add_subdirectory(fixtures)
add_subdirectory(registration)
add_subdirectory(perception)
add_subdirectory(servo)
add_subdirectory(sim)
add_subdirectory(datasets)
add_subdirectory(cad)
add_subdirectory(transport)
add_subdirectory(studies)
add_subdirectory(apps)

if(VSFIX_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VSFIX_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(VSFIX_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
