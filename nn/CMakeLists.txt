# cemrrl_nn: layers with forward/backward, Adam, schedules, flat parameter buffers.
# Depends on Eigen and cemrrl_base only (docs/architecture.md §4: no protobuf, no DDS).
add_library(cemrrl_nn
  src/param_buffer.cc
  src/linear.cc
  src/activation.cc
  src/layer_norm.cc
  src/threads.cc
  src/mlp.cc
  src/squashed_gaussian.cc
  src/twin_q.cc
  src/loss.cc
  src/adam.cc
  src/schedule.cc
  src/policy.cc
  src/discrete_actions.cc
)
target_include_directories(cemrrl_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cemrrl_nn PUBLIC cemrrl_base Eigen3::Eigen)

cemrrl_add_bench(nn_bench bench/nn_bench.cc LIBS cemrrl_nn)

# Attention encoder (docs/behaviour.md §5.7), owned by "attn".
target_sources(cemrrl_nn PRIVATE src/attention.cc src/attention_kernels.cc)
cemrrl_add_bench(attention_bench bench/attention_bench.cc LIBS cemrrl_nn)
