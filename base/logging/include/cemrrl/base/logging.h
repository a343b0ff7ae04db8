// One log format for every CEMRRL process:
//   2026-12-12 17:30:01.123 [learner-ac] [info] message
#pragma once

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <string>

namespace cemrrl {

// Installs a stderr logger named `role` as the default logger. Level from the
// CEMRRL_LOG_LEVEL environment variable (trace, debug, info, warn, error), default info.
inline void InitLogging(const std::string& role) {
  auto logger = spdlog::stderr_color_mt(role);
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e [%n] [%l] %v");
  if (const char* lvl = std::getenv("CEMRRL_LOG_LEVEL")) {
    logger->set_level(spdlog::level::from_str(lvl));
  }
  spdlog::set_default_logger(logger);
}

}  // namespace cemrrl
