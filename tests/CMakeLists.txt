# One folder of tests per library; each folder's CMakeLists adds its tests one line each.
cemrrl_optional_subdirectory(sim)
cemrrl_optional_subdirectory(nn)
cemrrl_optional_subdirectory(planner)
cemrrl_optional_subdirectory(replay)
cemrrl_optional_subdirectory(idl)
cemrrl_optional_subdirectory(learner)
cemrrl_optional_subdirectory(actor)
cemrrl_optional_subdirectory(run)
cemrrl_optional_subdirectory(deploy)
cemrrl_optional_subdirectory(policy)

# The rooms' include rule, read from the sources (docs/architecture.md).
get_filename_component(CEMRRL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
cemrrl_add_test(layering_test layering_test.cc TIMEOUT 60)
target_compile_definitions(layering_test PRIVATE CEMRRL_SOURCE_DIR="${CEMRRL_ROOT}")
