# Multi-process tests of the distributed runtime (owner: procs): each starts real `cemrrl
# actor` / `cemrrl learner` processes on loopback DDS, a unique run id and domain per test.
get_filename_component(CEMRRL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
foreach(name procs_equivalence_test procs_malformed_test procs_instance_test)
  cemrrl_add_test(${name} ${name}.cc TIMEOUT 120 LABELS dds
    LIBS cemrrl_run cemrrl_idl cemrrl_idl_bridge cemrrl_proto)
  target_compile_definitions(${name} PRIVATE CEMRRL_BIN="$<TARGET_FILE:cemrrl>"
                                             CEMRRL_SOURCE_DIR="${CEMRRL_ROOT}")
  add_dependencies(${name} cemrrl)
endforeach()
cemrrl_add_test(procs_bridge_test procs_bridge_test.cc TIMEOUT 60 LIBS cemrrl_idl_bridge)
