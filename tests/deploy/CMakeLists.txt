# Tests of the `cemrrl` front-end: run the built binary (its path is compiled in).
cemrrl_add_test(deploy_cli_test cli_test.cc TIMEOUT 60 LIBS cemrrl_base)
target_compile_definitions(deploy_cli_test PRIVATE CEMRRL_BIN="$<TARGET_FILE:cemrrl>")
add_dependencies(deploy_cli_test cemrrl)
