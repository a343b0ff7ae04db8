#include "cemrrl/run/util.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "cemrrl/sim/scenario.h"

namespace cemrrl::run {

Result<std::vector<int>> ParseIntList(std::string_view text, std::string_view flag) {
  std::vector<int> out;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t comma = std::min(text.find(',', pos), text.size());
    const std::string_view item = text.substr(pos, comma - pos);
    int value = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size() || value < 0 ||
        value > 32) {
      return InvalidArgument(std::string(flag) + " '" + std::string(text) + "': entry '" +
                             std::string(item) + "' is not an integer in [0, 32]");
    }
    out.push_back(value);
    pos = comma + 1;
  }
  return out;
}

std::string WithScenarioParam(const std::string& spec, const std::string& kv) {
  const size_t close = spec.rfind(')');
  if (close == std::string::npos) return spec + "(" + kv + ")";
  const bool empty = spec.find('(') + 1 == close;
  return spec.substr(0, close) + (empty ? "" : ",") + kv + spec.substr(close);
}

std::optional<std::string> TakeScenarioParam(std::string* spec, const std::string& key) {
  // A malformed spec is left as it is, for MakeScenario to name the problem.
  Result<sim::ScenarioSpec> parsed = sim::ParseScenarioSpec(*spec);
  if (!parsed.ok()) return std::nullopt;
  const auto it = parsed->params.find(key);
  if (it == parsed->params.end()) return std::nullopt;
  std::string value = it->second;
  parsed->params.erase(it);
  *spec = sim::FormatScenarioSpec(*parsed);
  return value;
}

Status EnsureWritableDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    return InvalidArgument("--out '" + dir + "': cannot create directory" +
                           (ec ? " (" + ec.message() + ")" : std::string()));
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    return InvalidArgument("--out '" + dir + "': directory is not writable");
  }
  return OkStatus();
}

Status WriteTextFile(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp";
  // A failed write or rename must not leave its half-written temporary behind.
  auto failed = [&tmp](Status s) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return s;
  };
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return InvalidArgument("cannot write '" + path + "'");
    f << contents;
    f.flush();
    if (!f) return failed(Internal("write to '" + tmp + "' failed"));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return failed(Internal("rename '" + tmp + "' → '" + path + "': " + ec.message()));
  return OkStatus();
}

Result<std::FILE*> OpenCsvForAppend(const std::string& path, const char* header,
                                    std::string_view what) {
  const std::filesystem::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  const bool fresh = !std::filesystem::exists(p) || std::filesystem::file_size(p, ec) == 0;
  std::FILE* f = std::fopen(path.c_str(), "a");
  if (!f) return InvalidArgument(std::string(what) + " '" + path + "': " + std::strerror(errno));
  if (fresh) std::fputs(header, f);
  return f;
}

int ReportError(std::string_view command, const Status& status) {
  std::fprintf(stderr, "cemrrl %.*s: %s\n", static_cast<int>(command.size()), command.data(),
               status.message().c_str());
  switch (status.code()) {
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kNotFound:
    case ErrorCode::kDataLoss:
    case ErrorCode::kFailedPrecondition:
      return 2;
    default:
      return 1;
  }
}

ProgressLine::ProgressLine(double max_hz)
    : start_(Clock::now()), last_(start_), tty_(::isatty(STDERR_FILENO) != 0) {
  // Not a terminal: a plain line every 5 s at most (CI logs, files).
  min_interval_ = tty_ ? 1.0 / max_hz : 5.0;
}

void ProgressLine::Update(const std::string& text, bool force) {
  text_ = text;
  pending_ = true;
  const Clock::time_point now = Clock::now();
  if (!force && std::chrono::duration<double>(now - last_).count() < min_interval_) return;
  last_ = now;
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", text_.c_str());
  } else {
    std::fprintf(stderr, "%s\n", text_.c_str());
  }
  std::fflush(stderr);
  pending_ = false;
}

void ProgressLine::Finish() {
  if (text_.empty()) return;
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s\n", text_.c_str());
  } else if (pending_) {  // a plain line already shows the last text unless pending
    std::fprintf(stderr, "%s\n", text_.c_str());
  }
  std::fflush(stderr);
  text_.clear();
}

double ProgressLine::elapsed_seconds() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

std::string FormatRate(double per_second) {
  char buf[32];
  if (!std::isfinite(per_second)) return "–";
  if (per_second >= 1e6) {
    std::snprintf(buf, sizeof(buf), "%.2fM", per_second / 1e6);
  } else if (per_second >= 1e4) {
    std::snprintf(buf, sizeof(buf), "%.1fk", per_second / 1e3);
  } else {
    std::snprintf(buf, sizeof(buf), "%.1f", per_second);
  }
  return buf;
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "–";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", s / 3600, (s / 60) % 60);
  } else if (s >= 60) {
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%lds", s);
  }
  return buf;
}

Status CheckKeepCheckpoints(int keep) {
  if (keep >= 0) return OkStatus();
  return InvalidArgument("--keep-checkpoints " + std::to_string(keep) + ": must be >= 0 (0 = all)");
}

}  // namespace cemrrl::run
