# cemrrl_actor: the rollout loop (K envs, decentralised policies, weight swap). Depends on
# sim and nn only (docs/architecture.md §4: never on learner training code).
file(GLOB CEMRRL_ACTOR_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(cemrrl_actor ${CEMRRL_ACTOR_SRCS})
target_include_directories(cemrrl_actor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cemrrl_actor PUBLIC cemrrl_sim cemrrl_nn cemrrl_base)

# process/: the DDS actor process loop (cemrrl_actor_process), needs the idl bridge.
if(TARGET cemrrl_idl_bridge)
  add_subdirectory(process)
endif()
