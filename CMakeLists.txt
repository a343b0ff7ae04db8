cmake_minimum_required(VERSION 3.25)
project(cemrrl VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the simulator and the networks are only useful fast.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(CEMRRL_NATIVE "Compile with -march=native (fast, not portable)" ON)
option(CEMRRL_BUILD_TESTS "Build the gtest suite" ON)
option(CEMRRL_BUILD_BENCH "Build the Google Benchmark programs" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12 reports false positives inside its own AVX-512 intrinsics headers (via Eigen).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-maybe-uninitialized)
endif()
if(CEMRRL_NATIVE)
  add_compile_options(-march=native)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Threads REQUIRED)
if(CEMRRL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()
if(CEMRRL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

include(cmake/CemrrlHelpers.cmake)

# Dependencies run one way (docs/architecture.md; tests/layering_test.cc checks the
# includes): base <- sim, nn <- replay, actor, learner; base <- idl; all of them <- run <-
# deploy's commands. deploy/policy, the installable inference library, sits beside sim.
add_subdirectory(base)
add_subdirectory(sim)
add_subdirectory(nn)
add_subdirectory(planner)
add_subdirectory(replay)
add_subdirectory(idl)
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(run)
add_subdirectory(deploy)
if(CEMRRL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
