# Tests of the `cemrrl` front-end: every *_test.cc runs the built binary (its path and the
# source tree, for the shipped configs, are compiled in).
get_filename_component(CEMRRL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${tests})
  get_filename_component(name ${src} NAME_WE)
  cemrrl_add_test(deploy_${name} ${src} TIMEOUT 60 LIBS cemrrl_base)
  target_compile_definitions(deploy_${name} PRIVATE CEMRRL_BIN="$<TARGET_FILE:cemrrl>"
                                                    CEMRRL_SOURCE_DIR="${CEMRRL_ROOT}")
  add_dependencies(deploy_${name} cemrrl)
endforeach()

# procs/: multi-process tests of `cemrrl actor` / `cemrrl learner` (owner: procs).
cemrrl_optional_subdirectory(procs)

# Five multi-process scenarios (a secured launch, two run-id clashes): more than a minute
# on a loaded 2-core host.
set_tests_properties(deploy_distributed_security_test PROPERTIES TIMEOUT 150)
# Two multi-host scenarios in network namespaces (one secured discovery across three hosts).
set_tests_properties(deploy_distributed_netns_test PROPERTIES TIMEOUT 150)
# Four restart scenarios of ~15 s each, and five loopback runs (two of them for the lag
# gate): past a minute on a loaded 2-core host.
set_tests_properties(deploy_distributed_restart_test PROPERTIES TIMEOUT 150)
set_tests_properties(deploy_distributed_loopback_test PROPERTIES TIMEOUT 120)
# Two learner stalls (4 s and 13 s) with their recoveries, and a clean stop: ~45 s alone.
set_tests_properties(deploy_distributed_stall_test PROPERTIES TIMEOUT 150)
# At least each test's own worst-case waits, so a stuck run fails on its assertion (which
# says what it waited for) rather than on ctest's timeout: the resume test's waits add up to
# 465 s, the isolation test waits up to 80 s, the train CLI test runs 17 trainings.
set_tests_properties(deploy_distributed_resume_test PROPERTIES TIMEOUT 480)
set_tests_properties(deploy_distributed_isolation_test PROPERTIES TIMEOUT 120)
set_tests_properties(deploy_train_cli_test PROPERTIES TIMEOUT 180)

# A slow disk for the launcher and its children (LD_PRELOAD, distributed_slow_disk_test).
add_library(cemrrl_slow_fsync MODULE slow_fsync.cc)
target_link_libraries(cemrrl_slow_fsync PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(deploy_distributed_slow_disk_test
                           PRIVATE SLOW_FSYNC_LIB="$<TARGET_FILE:cemrrl_slow_fsync>")
add_dependencies(deploy_distributed_slow_disk_test cemrrl_slow_fsync)
set_tests_properties(deploy_distributed_slow_disk_test PROPERTIES TIMEOUT 180)

# The long multi-process tests first (ctest -j runs the highest COST first; a fresh clone
# has no timings of its own): the slow-disk one mostly sleeps in fsync, and started last it
# ran alone for a minute at the end of CI.
set_tests_properties(deploy_distributed_slow_disk_test PROPERTIES COST 60)
set_tests_properties(deploy_distributed_restart_test PROPERTIES COST 50)
set_tests_properties(deploy_distributed_resume_test PROPERTIES COST 32)
set_tests_properties(deploy_distributed_loopback_test PROPERTIES COST 30)
set_tests_properties(deploy_distributed_netns_test PROPERTIES COST 18)
