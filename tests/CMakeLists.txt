# One folder of tests per library; each folder's CMakeLists adds its tests one line each.
cemrrl_optional_subdirectory(sim)
cemrrl_optional_subdirectory(nn)
cemrrl_optional_subdirectory(replay)
cemrrl_optional_subdirectory(idl)
cemrrl_optional_subdirectory(learner)
cemrrl_optional_subdirectory(actor)
cemrrl_optional_subdirectory(deploy)
cemrrl_optional_subdirectory(policy)
