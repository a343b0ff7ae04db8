# cemrrl_actor: the rollout loop (K envs, decentralised policies, weight swap). Depends on
# sim and nn only (docs/architecture.md: never on learner training code, never on the
# transport; the DDS actor process that wraps it lives in run/).
file(GLOB CEMRRL_ACTOR_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(cemrrl_actor ${CEMRRL_ACTOR_SRCS})
target_include_directories(cemrrl_actor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cemrrl_actor PUBLIC cemrrl_sim cemrrl_nn cemrrl_base)
