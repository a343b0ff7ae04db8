add_subdirectory(policy)  # the deployable inference library (no training code)

# The `cemrrl` front-end: main.cc plus one cmd_*.cc per subcommand, each parsing its flags
# and calling the run library (run/).
file(GLOB CEMRRL_CMD_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_executable(cemrrl ${CEMRRL_CMD_SRCS})
target_include_directories(cemrrl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cemrrl PRIVATE CLI11::CLI11 cemrrl_logging cemrrl_base)
target_link_libraries(cemrrl PRIVATE cemrrl_run cemrrl_policy cemrrl_idl_bridge)
set_target_properties(cemrrl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
