# proto/: protobuf disk formats (run configuration, checkpoints).
# dds/: DDS topic types compiled by idlc, RAII wrappers, QoS, validation.
cemrrl_optional_subdirectory(proto)
cemrrl_optional_subdirectory(dds)
