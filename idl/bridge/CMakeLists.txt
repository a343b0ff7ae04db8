# cemrrl_idl_bridge: the one place where the components' plain records (nn/experience.h)
# become the transport's messages (idl/dds messages.h) and back (docs/architecture.md §4). A
# separate target so cemrrl_idl itself stays free of our other libraries.
add_library(cemrrl_idl_bridge src/bridge.cc)
target_include_directories(cemrrl_idl_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cemrrl_idl_bridge PUBLIC cemrrl_idl cemrrl_nn cemrrl_base)
