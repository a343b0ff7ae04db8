# DDS transport tests (owner: idl/dds). Included by tests/idl/CMakeLists.txt; each test
# runs real Cyclone DDS in-process on deploy/cyclonedds/loopback.xml (built in).
cemrrl_add_test(dds_roundtrip_test ${CMAKE_CURRENT_LIST_DIR}/dds_roundtrip_test.cc
  LIBS cemrrl_idl TIMEOUT 60 LABELS dds)
cemrrl_add_test(dds_partition_test ${CMAKE_CURRENT_LIST_DIR}/dds_partition_test.cc
  LIBS cemrrl_idl TIMEOUT 60 LABELS dds)
cemrrl_add_test(dds_weights_test ${CMAKE_CURRENT_LIST_DIR}/dds_weights_test.cc
  LIBS cemrrl_idl TIMEOUT 60 LABELS dds)
cemrrl_add_test(dds_validate_test ${CMAKE_CURRENT_LIST_DIR}/dds_validate_test.cc
  LIBS cemrrl_idl TIMEOUT 60 LABELS dds)
cemrrl_add_test(dds_backpressure_test ${CMAKE_CURRENT_LIST_DIR}/dds_backpressure_test.cc
  LIBS cemrrl_idl TIMEOUT 60 LABELS dds)
cemrrl_add_test(dds_batching_test ${CMAKE_CURRENT_LIST_DIR}/dds_batching_test.cc
  LIBS cemrrl_idl Threads::Threads TIMEOUT 60 LABELS dds)
cemrrl_add_test(dds_packed_step_test ${CMAKE_CURRENT_LIST_DIR}/dds_packed_step_test.cc
  LIBS cemrrl_idl TIMEOUT 60 LABELS dds)
# DDS Security attack replays: attackers are this binary re-executed (--attacker).
cemrrl_add_test(dds_security_test ${CMAKE_CURRENT_LIST_DIR}/dds_security_test.cc
  LIBS cemrrl_idl Threads::Threads TIMEOUT 120 LABELS dds)
