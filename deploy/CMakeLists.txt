add_subdirectory(policy)  # the deployable inference library (no training code)

# The `cemrrl` front-end: main.cc plus one cmd_*.cc per subcommand.
file(GLOB CEMRRL_CMD_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_executable(cemrrl ${CEMRRL_CMD_SRCS})
target_include_directories(cemrrl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cemrrl PRIVATE CLI11::CLI11 cemrrl_logging cemrrl_base)
# Optional libraries, linked as they come into existence.
foreach(lib cemrrl_sim cemrrl_nn cemrrl_replay cemrrl_proto cemrrl_idl cemrrl_actor cemrrl_learner
            cemrrl_inproc cemrrl_policy)
  if(TARGET ${lib})
    target_link_libraries(cemrrl PRIVATE ${lib})
  endif()
endforeach()
set_target_properties(cemrrl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
