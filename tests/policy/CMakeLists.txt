# The deployable inference library: exported files act as their checkpoints, bad files are
# refused; the library's example drives a team with them. Runs the built `cemrrl` (train,
# export, eval) and `cemrrl-drive-team`, and compares in process.
get_filename_component(CEMRRL_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
cemrrl_add_test(policy_team_policy_test team_policy_test.cc TIMEOUT 120
                LIBS cemrrl_policy cemrrl_learner cemrrl_proto cemrrl_sim)
target_compile_definitions(policy_team_policy_test PRIVATE CEMRRL_BIN="$<TARGET_FILE:cemrrl>"
                           CEMRRL_DRIVE_TEAM="$<TARGET_FILE:cemrrl-drive-team>"
                           CEMRRL_SOURCE_DIR="${CEMRRL_ROOT}")
target_include_directories(policy_team_policy_test PRIVATE ${CEMRRL_ROOT}/tests/deploy)
add_dependencies(policy_team_policy_test cemrrl cemrrl-drive-team)
