# cemrrl_learner: MR-SAC (CTDE), the CEMRRL intrinsic reward, checkpoints. Depends on nn,
# replay, sim (dimensions), the planner (the oracle teacher) and the protobuf formats; never on the actor or the transport
# (the in-process trainer and the learner process that compose them live in run/).
file(GLOB CEMRRL_LEARNER_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(cemrrl_learner ${CEMRRL_LEARNER_SRCS})
target_include_directories(cemrrl_learner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cemrrl_learner PUBLIC cemrrl_nn cemrrl_replay cemrrl_sim cemrrl_base
                                            cemrrl_proto
                                     PRIVATE cemrrl_logging cemrrl_planner)

cemrrl_add_bench(sac_bench bench/sac_bench.cc LIBS cemrrl_learner)
