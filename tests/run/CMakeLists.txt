# The run library (run/) called directly: the in-process trainer, its checkpoints and
# resume, and the wiring parts that need no child process. Every *_test.cc is one program.
get_filename_component(CEMRRL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${tests})
  get_filename_component(name ${src} NAME_WE)
  cemrrl_add_test(run_${name} ${src} LIBS cemrrl_run)
  target_compile_definitions(run_${name} PRIVATE CEMRRL_SOURCE_DIR="${CEMRRL_ROOT}")
endforeach()
# The learner process's episode assembler on its own (a private header of the library).
target_include_directories(run_episode_assembler_test PRIVATE ${CEMRRL_ROOT}/run/src)
target_link_libraries(run_episode_assembler_test PRIVATE cemrrl_idl cemrrl_idl_bridge)
