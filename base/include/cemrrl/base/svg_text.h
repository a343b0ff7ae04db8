// Text helpers of the SVG writers (trajectory figures in sim/, learning curves in deploy/):
// printf-style appends and XML escaping of labels.
#pragma once

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <string>

namespace cemrrl {

// Appends printf-formatted text (at most 1023 characters per call) to *out.
inline void Appendf(std::string* out, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
inline void Appendf(std::string* out, const char* fmt, ...) {
  char buf[1024];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buf, sizeof(buf), fmt, args);
  va_end(args);
  if (n > 0) out->append(buf, std::min<size_t>(static_cast<size_t>(n), sizeof(buf) - 1));
}

// The text with &, <, > and " as XML entities, for labels inside SVG elements.
inline std::string EscapeXml(const std::string& s) {
  std::string r;
  for (const char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      default: r += c;
    }
  }
  return r;
}

}  // namespace cemrrl
