# Header-only project basics with no dependencies: result type and CHECK.
add_library(cemrrl_base INTERFACE)
target_include_directories(cemrrl_base INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# spdlog set-up shared by every process (one log format for the whole system); its own
# include folder, so only what links spdlog can include it.
add_library(cemrrl_logging INTERFACE)
target_include_directories(cemrrl_logging INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/logging/include)
target_link_libraries(cemrrl_logging INTERFACE spdlog::spdlog)
