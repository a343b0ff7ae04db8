# cemrrl_replay: transition ring buffer with an episode index and uniform samplers.
add_library(cemrrl_replay
  src/transition_buffer.cc
  src/transition_buffer_snapshot.cc)
target_include_directories(cemrrl_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cemrrl_replay PUBLIC cemrrl_base Threads::Threads)

cemrrl_add_bench(replay_bench bench/replay_bench.cc LIBS cemrrl_replay)
