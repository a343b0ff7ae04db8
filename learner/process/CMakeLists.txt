# cemrrl_learner_process: the DDS learner process loops (intrinsic / actor-critic roles).
# Separate from cemrrl_learner, which never sees the transport (docs/architecture.md §4).
add_library(cemrrl_learner_process
  learner_process.cc episode_assembler.cc intrinsic_role.cc ac_role.cc weights_publisher.cc
  role_common.cc)
target_include_directories(cemrrl_learner_process PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                           PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cemrrl_learner_process PUBLIC cemrrl_learner
                      PRIVATE cemrrl_idl cemrrl_idl_bridge cemrrl_logging Threads::Threads)
# The `cemrrl` front-end (deploy/, configured later) runs this loop: link it in once
# every folder has been read.
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL
  target_link_libraries cemrrl PRIVATE cemrrl_learner_process)
