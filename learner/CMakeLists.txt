# cemrrl_learner: MR-SAC (CTDE), the CEMRRL intrinsic reward, the in-process loop,
# checkpoints. Depends on nn, replay, sim (dimensions), and the protobuf formats.
file(GLOB CEMRRL_LEARNER_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(cemrrl_learner ${CEMRRL_LEARNER_SRCS})
target_include_directories(cemrrl_learner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cemrrl_learner PUBLIC cemrrl_nn cemrrl_replay cemrrl_sim cemrrl_base)
if(TARGET cemrrl_proto)
  target_link_libraries(cemrrl_learner PUBLIC cemrrl_proto)
endif()
target_link_libraries(cemrrl_learner PRIVATE cemrrl_logging)

file(GLOB CEMRRL_LEARNER_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc)
foreach(src ${CEMRRL_LEARNER_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  cemrrl_add_bench(${name} ${src} LIBS cemrrl_learner)
endforeach()

# cemrrl_inproc: Algorithm 1 in one process (InProcessTrainer). A separate target because it
# composes the rollout actor with the learners; cemrrl_learner itself never depends on actor/.
file(GLOB CEMRRL_INPROC_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/inproc/*.cc)
add_library(cemrrl_inproc ${CEMRRL_INPROC_SRCS})
target_link_libraries(cemrrl_inproc PUBLIC cemrrl_learner cemrrl_actor)
if(TARGET inproc_bench)
  target_link_libraries(inproc_bench PRIVATE cemrrl_inproc)
endif()

# process/: the DDS learner process loops (cemrrl_learner_process), needs the idl bridge.
if(TARGET cemrrl_idl_bridge)
  add_subdirectory(process)
endif()
