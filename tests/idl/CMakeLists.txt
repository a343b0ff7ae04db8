# Protobuf disk-format tests (proto_*_test.cc); the DDS tests live in dds.cmake (its owner's).
# The repository root (= CMAKE_SOURCE_DIR in the full build) locates deploy/configs/*.pbtxt.
get_filename_component(CEMRRL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
file(GLOB CEMRRL_PROTO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/proto_*_test.cc)
foreach(src ${CEMRRL_PROTO_TESTS})
  get_filename_component(name ${src} NAME_WE)
  cemrrl_add_test(${name} ${src} LIBS cemrrl_proto)
  target_compile_definitions(${name} PRIVATE CEMRRL_SOURCE_DIR="${CEMRRL_ROOT}")
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dds.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/dds.cmake)
endif()
# The config layer's replay memory estimate against learner::RecordLayout (needs the learner).
cemrrl_add_test(config_replay_memory_test ${CMAKE_CURRENT_SOURCE_DIR}/config_replay_memory_test.cc
  LIBS cemrrl_proto cemrrl_learner)
target_compile_definitions(config_replay_memory_test PRIVATE CEMRRL_SOURCE_DIR="${CEMRRL_ROOT}")
