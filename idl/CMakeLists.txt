# proto/: protobuf disk formats (run configuration, checkpoints).
# dds/: DDS topic types compiled by idlc, RAII wrappers, QoS, validation.
cemrrl_optional_subdirectory(proto)
cemrrl_optional_subdirectory(dds)
# bridge/: nn records <-> DDS messages (needs cemrrl_nn, added before idl/).
if(TARGET cemrrl_nn AND TARGET cemrrl_idl)
  cemrrl_optional_subdirectory(bridge)
endif()
