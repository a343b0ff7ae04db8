# cemrrl_actor_process: the DDS actor process loop (ActorProcess). Its own target so the
# RolloutActor (cemrrl_actor) used by the in-process trainer links no transport.
add_library(cemrrl_actor_process actor_process.cc actor_transport.cc)
target_include_directories(cemrrl_actor_process PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cemrrl_actor_process PUBLIC cemrrl_actor
                      PRIVATE cemrrl_idl cemrrl_idl_bridge cemrrl_logging)
# The `cemrrl` front-end (deploy/, configured later) runs this loop: link it in once
# every folder has been read.
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL
  target_link_libraries cemrrl PRIVATE cemrrl_actor_process)
