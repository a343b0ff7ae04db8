# cemrrl_proto: protobuf disk formats (run configuration, checkpoints) and their loaders.
set(CEMRRL_PROTO_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen/cemrrl/proto)
set(CEMRRL_PROTOS config checkpoint)
set(CEMRRL_PROTO_SRCS)
foreach(p ${CEMRRL_PROTOS})
  list(APPEND CEMRRL_PROTO_SRCS ${CEMRRL_PROTO_GEN}/${p}.pb.cc)
  add_custom_command(
    OUTPUT ${CEMRRL_PROTO_GEN}/${p}.pb.cc ${CEMRRL_PROTO_GEN}/${p}.pb.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CEMRRL_PROTO_GEN}
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
            --cpp_out=${CEMRRL_PROTO_GEN} ${CMAKE_CURRENT_SOURCE_DIR}/${p}.proto
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${p}.proto ${CMAKE_CURRENT_SOURCE_DIR}/config.proto
    COMMENT "protoc ${p}.proto")
endforeach()

add_library(cemrrl_proto
  ${CEMRRL_PROTO_SRCS}
  src/config.cc
  src/config_path.cc
  src/config_validate.cc
  src/checkpoint.cc)
# Generated headers are included as "cemrrl/proto/<name>.pb.h".
target_include_directories(cemrrl_proto PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(cemrrl_proto PUBLIC cemrrl_base protobuf::libprotobuf)
