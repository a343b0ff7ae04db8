# cemrrl_planner: a model-predictive team planner (CEM over joint action sequences) and the
# crowd forecasts it plans against; as a policy, the privileged oracle and the planner each
# robot runs on its own perception. Depends on sim and base only, so the in-process trainer
# and an actor can call it per step (a teacher to distil, a residual's base).
add_library(cemrrl_planner src/crowd_forecast.cc src/team_planner.cc src/planner_policy.cc)
target_include_directories(cemrrl_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cemrrl_planner PUBLIC cemrrl_sim cemrrl_base)

cemrrl_add_bench(planner_bench bench/planner_bench.cc LIBS cemrrl_planner)
