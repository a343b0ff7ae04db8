# cemrrl_run: the run wiring, composing the rooms below it into runs. The in-process trainer
# (Algorithm 1), the DDS actor and learner processes, the launcher and its monitor,
# evaluation and validation, the run folder and seeds. The `cemrrl` commands in deploy/
# parse flags and call this library; its tests call it directly (tests/run/).
file(GLOB CEMRRL_RUN_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)

# `cemrrl --version` and every run folder's record of the binary: the project version and,
# in a git checkout, `git describe` as of the last CMake configure (re-run cmake to refresh).
execute_process(
  COMMAND git describe --always --dirty
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  OUTPUT_VARIABLE CEMRRL_GIT_DESCRIBE
  OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET
  RESULT_VARIABLE CEMRRL_GIT_RESULT)
if(NOT CEMRRL_GIT_RESULT EQUAL 0 OR CEMRRL_GIT_DESCRIBE STREQUAL "")
  set(CEMRRL_GIT_DESCRIBE "")
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/version.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/gen/cemrrl/run/version.h @ONLY)

add_library(cemrrl_run ${CEMRRL_RUN_SRCS})
target_include_directories(cemrrl_run PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                             ${CMAKE_CURRENT_BINARY_DIR}/gen
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cemrrl_run
  PUBLIC cemrrl_learner cemrrl_actor cemrrl_planner cemrrl_sim cemrrl_nn cemrrl_proto cemrrl_idl
         cemrrl_policy_sim cemrrl_base
  PRIVATE cemrrl_idl_bridge cemrrl_logging Threads::Threads)

cemrrl_add_bench(inproc_bench bench/inproc_bench.cc LIBS cemrrl_run)
