#include "plot_runs.h"

#include <spdlog/spdlog.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <map>
#include <regex>

#include "cemrrl/idl/config.h"

namespace cemrrl::deploy::plot {
namespace fs = std::filesystem;
namespace {

// RFC 4180 fields: eval.csv quotes a method name with a comma in it ("Oracle (privileged, H
// 20, ...)"), with "" for a quote inside.
std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c != '"') {
        out.back() += c;
      } else if (i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else {
        quoted = false;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

// A CSV read whole, with the header's columns by name. Every row has the header's count.
struct Csv {
  std::string path;
  std::map<std::string, size_t> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> line_of;  // 1-based file line of each row

  // The first of `names` that is a column; error naming them all otherwise.
  Result<size_t> Column(std::initializer_list<const char*> names) const {
    std::string wanted;
    for (const char* n : names) {
      if (auto it = columns.find(n); it != columns.end()) return it->second;
      wanted += (wanted.empty() ? "'" : " or '") + std::string(n) + "'";
    }
    return InvalidArgument(path + ": no column " + wanted + " in the header");
  }
  Result<double> Number(size_t row, size_t col) const {
    const std::string& s = rows[row][col];
    if (s == "nan" || s == "-nan") return std::numeric_limits<double>::quiet_NaN();
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || end != s.data() + s.size()) {
      return InvalidArgument(path + " line " + std::to_string(line_of[row]) + ": '" + s +
                             "' is not a number");
    }
    return v;
  }
};

Result<Csv> ReadCsv(const std::string& path, std::string_view what) {
  // A directory opens as a stream, and reading it then throws: refuse it by name first.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return InvalidArgument(std::string(what) + " '" + path + "': is a directory, not a CSV file");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) return NotFound(std::string(what) + " '" + path + "': cannot open");
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  // A run still training appends a row at a time: a last line without its newline is the
  // row being written, not damage.
  if (!text.empty() && text.back() != '\n') text.erase(text.rfind('\n') + 1);
  std::istringstream in(text);
  Csv csv;
  csv.path = path;
  std::string line;
  if (!std::getline(in, line) || line.empty()) {
    return InvalidArgument(std::string(what) + " '" + path + "': empty (no header)");
  }
  const std::vector<std::string> header = SplitCsv(line);
  for (size_t i = 0; i < header.size(); ++i) csv.columns[header[i]] = i;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    std::vector<std::string> fields = SplitCsv(line);
    if (fields.size() != header.size()) {
      return InvalidArgument(path + " line " + std::to_string(n) + ": " +
                             std::to_string(fields.size()) + " fields, the header has " +
                             std::to_string(header.size()));
    }
    csv.rows.push_back(std::move(fields));
    csv.line_of.push_back(n);
  }
  return csv;
}

Status LoadMetrics(const std::string& path, RunData* run) {
  CEMRRL_ASSIGN_OR_RETURN(Csv csv, ReadCsv(path, "metrics file"));
  CEMRRL_ASSIGN_OR_RETURN(size_t outcome, csv.Column({"outcome"}));
  CEMRRL_ASSIGN_OR_RETURN(size_t afe, csv.Column({"afe"}));
  // `train --inproc` writes ext_return_sum, the distributed launcher return_ext.
  CEMRRL_ASSIGN_OR_RETURN(size_t ret, csv.Column({"ext_return_sum", "return_ext"}));
  if (csv.rows.empty()) return InvalidArgument(path + ": no episodes");
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    const std::string& o = csv.rows[r][outcome];
    if (o != "success" && o != "collision" && o != "timeout") {
      return InvalidArgument(path + " line " + std::to_string(csv.line_of[r]) + ": outcome '" +
                             o + "' (expected success, collision or timeout)");
    }
    run->success.push_back(o == "success");
    run->collision.push_back(o == "collision");
    CEMRRL_ASSIGN_OR_RETURN(double v, csv.Number(r, ret));
    run->ext_return.push_back(v);
    CEMRRL_ASSIGN_OR_RETURN(v, csv.Number(r, afe));
    run->afe.push_back(v);
  }
  return OkStatus();
}

Status LoadValidation(const std::string& path, RunData* run) {
  CEMRRL_ASSIGN_OR_RETURN(Csv csv, ReadCsv(path, "validation file"));
  CEMRRL_ASSIGN_OR_RETURN(size_t episode, csv.Column({"episode"}));
  CEMRRL_ASSIGN_OR_RETURN(size_t success, csv.Column({"success"}));
  CEMRRL_ASSIGN_OR_RETURN(size_t humans, csv.Column({"humans"}));
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    CEMRRL_ASSIGN_OR_RETURN(double e, csv.Number(r, episode));
    CEMRRL_ASSIGN_OR_RETURN(double s, csv.Number(r, success));
    CEMRRL_ASSIGN_OR_RETURN(double h, csv.Number(r, humans));
    run->validation_episode.push_back(e);
    run->validation_success.push_back(s);
    run->validation_humans = static_cast<int>(h);
  }
  if (run->validation_humans < 0) run->validation_humans = 0;  // header only: present, empty
  return OkStatus();
}

// What differs between seeds of one configuration is blanked, the rest is the key.
std::string ConfigKey(const std::string& path) {
  Result<proto::RunConfig> c = idl::LoadConfig(path);
  if (!c.ok()) {
    spdlog::warn("{} not used for grouping: {}", path, c.status().message());
    return "";
  }
  c->clear_seed();
  c->clear_run_id();
  c->mutable_train()->clear_checkpoint_dir();
  c->mutable_train()->clear_metrics_path();
  c->mutable_train()->clear_episodes();  // a shorter run of the same config is the same
  c->clear_distributed();
  return idl::ConfigToText(*c);
}

// "tuned-mrsac-s2" -> "tuned-mrsac".
std::string WithoutSeedSuffix(const std::string& name) {
  static const std::regex kSeed(R"(^(.+?)[-_.](s|seed)[0-9]+$)");
  std::smatch m;
  return std::regex_match(name, m, kSeed) ? m[1].str() : name;
}

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  for (std::string& item : SplitCsv(s)) {
    if (!item.empty()) out.push_back(std::move(item));
  }
  return out;
}

}  // namespace

Result<RunData> LoadRun(const std::string& path) {
  std::error_code ec;
  RunData run;
  run.dir = path;
  fs::path dir = path, metrics = fs::path(path) / "metrics.csv";
  if (fs::is_regular_file(path, ec)) {
    metrics = path;
    dir = fs::path(path).parent_path();
  } else if (!fs::is_directory(path, ec)) {
    return NotFound("run '" + path + "': no such folder or file");
  } else if (!fs::is_regular_file(metrics, ec)) {
    return NotFound("run '" + path + "': no metrics.csv in it");
  }
  run.name = fs::absolute(dir, ec).lexically_normal().filename().string();
  if (run.name.empty()) run.name = fs::absolute(dir, ec).lexically_normal().parent_path().filename().string();
  CEMRRL_RETURN_IF_ERROR(LoadMetrics(metrics.string(), &run));
  if (fs::is_regular_file(dir / "validation.csv", ec)) {
    CEMRRL_RETURN_IF_ERROR(LoadValidation((dir / "validation.csv").string(), &run));
  }
  if (fs::is_regular_file(dir / "config.pbtxt", ec)) run.config_key = ConfigKey((dir / "config.pbtxt").string());
  return run;
}

Result<std::vector<RunGroup>> LoadGroups(const std::vector<std::string>& specs, bool group) {
  std::vector<RunGroup> groups;
  std::map<std::string, size_t> by_key;  // grouping key -> index in groups
  for (const std::string& spec : specs) {
    const size_t eq = spec.find('=');
    if (eq != std::string::npos) {
      RunGroup g{spec.substr(0, eq), {}};
      if (g.label.empty()) return InvalidArgument("run '" + spec + "': empty label before '='");
      const std::vector<std::string> dirs = SplitList(spec.substr(eq + 1));
      if (dirs.empty()) return InvalidArgument("run '" + spec + "': no folder after '='");
      for (const std::string& d : dirs) {
        CEMRRL_ASSIGN_OR_RETURN(RunData r, LoadRun(d));
        g.runs.push_back(std::move(r));
      }
      groups.push_back(std::move(g));
      continue;
    }
    CEMRRL_ASSIGN_OR_RETURN(RunData r, LoadRun(spec));
    const std::string label = group ? WithoutSeedSuffix(r.name) : r.name;
    const std::string key = !group ? "dir:" + spec
                            : r.config_key.empty() ? "name:" + label
                                                   : "config:" + r.config_key;
    if (auto it = by_key.find(key); it != by_key.end()) {
      groups[it->second].runs.push_back(std::move(r));
      continue;
    }
    by_key[key] = groups.size();
    groups.push_back({label, {}});
    groups.back().runs.push_back(std::move(r));
  }
  return groups;
}

std::vector<double> TrailingMean(const std::vector<double>& v, int window) {
  std::vector<double> out(v.size());
  double sum = 0;
  int count = 0;  // finite values in the window
  const size_t w = static_cast<size_t>(std::max(1, window));
  for (size_t i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i])) sum += v[i], ++count;
    if (i >= w && std::isfinite(v[i - w])) sum -= v[i - w], --count;
    out[i] = count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

Result<Baseline> LoadBaseline(const std::string& spec, int humans) {
  Baseline b;
  double v = 0;
  const auto [end, ec] = std::from_chars(spec.data(), spec.data() + spec.size(), v);
  if (!spec.empty() && ec == std::errc() && end == spec.data() + spec.size()) {
    if (!(v >= 0 && v <= 100)) {
      return InvalidArgument("--baseline " + spec + ": a success rate must be in [0, 100] %");
    }
    b.label = "baseline";
    b.success = v;
    return b;
  }
  CEMRRL_ASSIGN_OR_RETURN(Csv csv, ReadCsv(spec, "--baseline file"));
  CEMRRL_ASSIGN_OR_RETURN(size_t success, csv.Column({"success_pct"}));
  CEMRRL_ASSIGN_OR_RETURN(size_t h, csv.Column({"humans"}));
  if (csv.rows.empty()) return InvalidArgument("--baseline file '" + spec + "': no rows");
  size_t row = 0;
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    CEMRRL_ASSIGN_OR_RETURN(double n, csv.Number(r, h));
    if (static_cast<int>(n) == humans) {
      row = r;
      break;
    }
  }
  CEMRRL_ASSIGN_OR_RETURN(b.success, csv.Number(row, success));
  if (Result<size_t> c = csv.Column({"collision_pct"}); c.ok()) {
    CEMRRL_ASSIGN_OR_RETURN(b.collision, csv.Number(row, *c));
  }
  if (Result<size_t> a = csv.Column({"afe_m"}); a.ok()) {
    CEMRRL_ASSIGN_OR_RETURN(b.afe, csv.Number(row, *a));
  }
  Result<size_t> method = csv.Column({"method"});
  b.label = method.ok() ? csv.rows[row][*method] : "baseline";
  b.label += ", " + csv.rows[row][h] + " pedestrians";
  return b;
}

}  // namespace cemrrl::deploy::plot
