// Small helpers shared by the subcommands: flag parsing that reports the bad value, output
// files, and the live progress line on stderr.
#pragma once

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cemrrl/base/result.h"

namespace cemrrl::run {

// "5,7,9" → {5, 7, 9}; each entry an integer in [0, 32]. `flag` names the option in errors.
Result<std::vector<int>> ParseIntList(std::string_view text, std::string_view flag);

// Appends "k=v" to a scenario spec "name(...)" or bare "name".
std::string WithScenarioParam(const std::string& spec, const std::string& kv);
// Removes `key=value` from the spec's parameters and returns the value; nullopt (spec
// unchanged) when the spec does not set `key`.
std::optional<std::string> TakeScenarioParam(std::string* spec, const std::string& key);

// Creates `dir` (and parents) if needed and checks a file can be written in it.
Status EnsureWritableDir(const std::string& dir);

// Writes `contents` to `path` (temp file + rename, so readers never see half a file).
Status WriteTextFile(const std::string& path, const std::string& contents);

// Opens the CSV `path` for appending (parent folders created); a new or empty file gets
// `header` first. `what` names the file in the error ("metrics file").
Result<std::FILE*> OpenCsvForAppend(const std::string& path, const char* header,
                                    std::string_view what);

// Prints "cemrrl <command>: <message>" as one line on stderr and returns the exit code for
// the status (2 for bad input / configuration / data, 1 for runtime failures).
int ReportError(std::string_view command, const Status& status);

// --keep-checkpoints N: refused when negative (0 keeps every numbered checkpoint).
Status CheckKeepCheckpoints(int keep);

// A single live status line on stderr, redrawn in place at most `max_hz` times per second
// (on a terminal; otherwise one plain line every few seconds so logs stay readable).
class ProgressLine {
 public:
  explicit ProgressLine(double max_hz = 4.0);
  // Redraws with `text` if enough time passed since the last draw (or `force`).
  void Update(const std::string& text, bool force = false);
  // Draws the last text (if any) and ends the line.
  void Finish();
  double elapsed_seconds() const;

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_, last_;
  double min_interval_;
  bool tty_, pending_ = false;  // pending_: text_ not yet shown
  std::string text_;
};

// "12.3k", "456" for rates; "1m05s", "42s" for durations.
std::string FormatRate(double per_second);
std::string FormatDuration(double seconds);

}  // namespace cemrrl::run
