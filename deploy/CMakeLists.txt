add_subdirectory(policy)  # the deployable inference library (no training code)

# The `cemrrl` front-end: main.cc plus one cmd_*.cc per subcommand.
file(GLOB CEMRRL_CMD_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_executable(cemrrl ${CEMRRL_CMD_SRCS})
# `cemrrl --version`: the project version and, in a git checkout, `git describe` as of the
# last CMake configure (re-run cmake to refresh it); outside a git checkout, the version only.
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
               ${CMAKE_CURRENT_BINARY_DIR}/gen/version.h @ONLY)
target_include_directories(cemrrl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
                                          ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(cemrrl PRIVATE CLI11::CLI11 cemrrl_logging cemrrl_base)
# Optional libraries, linked as they come into existence.
foreach(lib cemrrl_sim cemrrl_nn cemrrl_replay cemrrl_proto cemrrl_idl cemrrl_actor cemrrl_learner
            cemrrl_inproc cemrrl_policy cemrrl_policy_sim)
  if(TARGET ${lib})
    target_link_libraries(cemrrl PRIVATE ${lib})
  endif()
endforeach()
set_target_properties(cemrrl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
