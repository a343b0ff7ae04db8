// Broken invariants (programming errors, never bad input): abort with the condition and
// the source location. Bad input goes through cemrrl::Status instead.
#pragma once

#include <cstdio>
#include <cstdlib>

#define CEMRRL_CHECK(cond)                                                          \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                 \
    }                                                                               \
  } while (0)

// CEMRRL_CHECK_MSG(n > 0, "batch size %d", n)
#define CEMRRL_CHECK_MSG(cond, ...)                                                  \
  do {                                                                               \
    if (!(cond)) {                                                                   \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond);  \
      std::fprintf(stderr, __VA_ARGS__);                                             \
      std::fputc('\n', stderr);                                                      \
      std::abort();                                                                  \
    }                                                                                \
  } while (0)
