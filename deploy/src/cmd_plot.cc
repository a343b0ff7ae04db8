// `cemrrl plot RUN... --out curves.svg`: learning curves of run folders as one SVG, with no
// Python: success rate, collision rate, extrinsic return and AFE over training episodes
// (trailing moving averages), plus validation success where validation.csv exists. Seeds of
// one configuration are one mean line with a band across them; a baseline is a dashed line.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "cemrrl/run/util.h"
#include "cemrrl/sim/evaluation.h"
#include "command.h"
#include "plot_chart.h"
#include "plot_runs.h"

namespace cemrrl::deploy {

using run::ReportError;
using run::WriteTextFile;
namespace {

using plot::RunData;
using plot::RunGroup;

struct PlotFlags {
  std::vector<std::string> runs;
  std::string out = "curves.svg";
  std::string csv;
  int window = 0;  // 0: chosen from the run length
  bool separate = false;
  std::string band = "minmax";
  std::vector<std::string> baselines;       // one dashed line each
  std::vector<std::string> baseline_labels;  // their legend texts, in the same order
  std::string title = "Learning curves";
  int max_points = 400;
};

constexpr const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                   "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
// The reference lines' colours, in the order --baseline gives them.
constexpr const char* kBaselineColors[] = {"#444444", "#8c564b", "#7f7f7f", "#bcbd22"};

// About 1/50 of the run, on the 1-2-5 scale, at least 10 episodes.
int DefaultWindow(size_t episodes) {
  const double target = std::max(10.0, static_cast<double>(episodes) / 50.0);
  int best = 10;
  for (int mag = 10; mag <= 100000; mag *= 10) {
    for (int m : {1, 2, 5}) {
      if (m * mag <= target) best = m * mag;
    }
  }
  return best;
}

// Mean across seeds at each index, and the band (min-max or 95% CI of the mean).
struct Aggregate {
  std::vector<double> mean, lo, hi;
};
Aggregate Across(const std::vector<std::vector<double>>& seeds, size_t n, const std::string& band) {
  Aggregate a;
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> v;
    for (const auto& s : seeds) {
      if (i < s.size() && std::isfinite(s[i])) v.push_back(s[i]);
    }
    if (v.empty()) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      a.mean.push_back(nan), a.lo.push_back(nan), a.hi.push_back(nan);
      continue;
    }
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
    a.mean.push_back(mean);
    if (band == "ci95" && v.size() > 1) {
      double ss = 0;
      for (double x : v) ss += (x - mean) * (x - mean);
      const double half = sim::StudentT95(static_cast<int>(v.size()) - 1) *
                          std::sqrt(ss / (v.size() - 1) / v.size());
      a.lo.push_back(mean - half), a.hi.push_back(mean + half);
    } else {
      a.lo.push_back(*std::min_element(v.begin(), v.end()));
      a.hi.push_back(*std::max_element(v.begin(), v.end()));
    }
  }
  return a;
}

// Every k-th index (and the last) so a series has at most `max_points` points.
std::vector<size_t> Subsample(size_t n, int max_points) {
  std::vector<size_t> idx;
  const size_t stride = std::max<size_t>(1, (n + max_points - 1) / std::max(1, max_points));
  for (size_t i = stride - 1; i < n; i += stride) idx.push_back(i);
  if (n > 0 && (idx.empty() || idx.back() != n - 1)) idx.push_back(n - 1);
  return idx;
}

struct Curve {  // one group's moving averages, drawn and written to --csv
  std::string label, color;
  size_t seeds = 0;
  std::vector<double> x;
  std::map<std::string, Aggregate> metric;  // "success", "collision", "return", "afe"
  std::vector<double> vx;                   // validation episodes all seeds have
  Aggregate validation;
};

Curve MakeCurve(const RunGroup& g, const std::string& color, int window, const PlotFlags& f) {
  Curve c{g.label, color, g.runs.size(), {}, {}, {}, {}};
  // Seeds are compared at equal episodes: the group ends where its shortest run does.
  size_t n = g.runs.front().success.size(), longest = n;
  for (const RunData& r : g.runs) n = std::min(n, r.success.size()), longest = std::max(longest, r.success.size());
  if (n < longest) {
    spdlog::info("'{}': runs have {} to {} episodes; drawn to {}", g.label, n, longest, n);
  }
  const std::vector<size_t> idx = Subsample(n, f.max_points);
  for (size_t i : idx) c.x.push_back(static_cast<double>(i + 1));
  auto add = [&](const std::string& name, std::vector<double> RunData::*field, double scale) {
    std::vector<std::vector<double>> seeds;
    for (const RunData& r : g.runs) {
      std::vector<double> m = plot::TrailingMean(r.*field, window);
      std::vector<double> picked;
      for (size_t i : idx) picked.push_back(scale * m[i]);
      seeds.push_back(std::move(picked));
    }
    c.metric[name] = Across(seeds, idx.size(), f.band);
  };
  add("success", &RunData::success, 100);
  add("collision", &RunData::collision, 100);
  add("return", &RunData::ext_return, 1);
  add("afe", &RunData::afe, 1);
  // Validation: the checkpoints every seed validated.
  bool all = true;
  for (const RunData& r : g.runs) all = all && r.validation_humans >= 0;
  if (all) {
    std::vector<double> common = g.runs.front().validation_episode;
    for (const RunData& r : g.runs) {
      std::vector<double> keep;
      for (double e : common) {
        if (std::find(r.validation_episode.begin(), r.validation_episode.end(), e) !=
            r.validation_episode.end()) {
          keep.push_back(e);
        }
      }
      common = std::move(keep);
    }
    std::vector<std::vector<double>> seeds;
    for (const RunData& r : g.runs) {
      std::vector<double> s;
      for (double e : common) {
        const size_t at = std::find(r.validation_episode.begin(), r.validation_episode.end(), e) -
                          r.validation_episode.begin();
        s.push_back(r.validation_success[at]);
      }
      seeds.push_back(std::move(s));
    }
    c.vx = common;
    c.validation = Across(seeds, common.size(), f.band);
  }
  return c;
}

plot::Line LineOf(const Curve& c, const std::vector<double>& x, const Aggregate& a, bool markers) {
  plot::Line l;
  l.label = c.seeds > 1 ? c.label + " (" + std::to_string(c.seeds) + " seeds)" : c.label;
  l.color = c.color;
  l.x = x;
  l.y = a.mean;
  if (c.seeds > 1) l.band_lo = a.lo, l.band_hi = a.hi;
  l.markers = markers;
  return l;
}

std::string CsvOf(const std::vector<Curve>& curves) {
  std::string out = "series,seeds,episode,success_pct,collision_pct,ext_return,afe\n";
  char buf[256];
  for (const Curve& c : curves) {
    for (size_t i = 0; i < c.x.size(); ++i) {
      std::snprintf(buf, sizeof(buf), ",%zu,%.0f,%.4g,%.4g,%.6g,%.4g\n", c.seeds, c.x[i],
                    c.metric.at("success").mean[i], c.metric.at("collision").mean[i],
                    c.metric.at("return").mean[i], c.metric.at("afe").mean[i]);
      out += "\"" + c.label + "\"" + buf;
    }
  }
  return out;
}

Status Plot(const PlotFlags& f) {
  if (f.runs.empty()) return InvalidArgument("give at least one run folder (or LABEL=DIR,DIR)");
  if (f.band != "minmax" && f.band != "ci95" && f.band != "none") {
    return InvalidArgument("--band '" + f.band + "': valid: minmax, ci95, none");
  }
  if (f.window < 0) return InvalidArgument("--window " + std::to_string(f.window) + ": must be >= 1 (leave it out for about 1/50 of the run)");
  CEMRRL_ASSIGN_OR_RETURN(std::vector<RunGroup> groups, plot::LoadGroups(f.runs, !f.separate));
  size_t longest = 0;
  int humans = -1;
  for (const RunGroup& g : groups) {
    for (const RunData& r : g.runs) {
      longest = std::max(longest, r.success.size());
      if (r.validation_humans > 0) humans = r.validation_humans;
    }
  }
  // Everything that can refuse the input comes before the first log line, so a refusal is
  // the one line ReportError prints.
  if (f.baseline_labels.size() > f.baselines.size()) {
    return InvalidArgument("--baseline-label: " + std::to_string(f.baseline_labels.size()) +
                           " labels for " + std::to_string(f.baselines.size()) +
                           " --baseline lines");
  }
  std::vector<plot::Baseline> baselines;
  for (size_t i = 0; i < f.baselines.size(); ++i) {
    CEMRRL_ASSIGN_OR_RETURN(plot::Baseline b, plot::LoadBaseline(f.baselines[i], humans));
    if (i < f.baseline_labels.size()) b.label = f.baseline_labels[i];
    baselines.push_back(std::move(b));
  }
  for (const RunGroup& g : groups) {
    std::string names;
    for (const RunData& r : g.runs) names += (names.empty() ? "" : ", ") + r.name;
    spdlog::info("'{}' = {} run(s): {}", g.label, g.runs.size(), names);
  }
  const int window = f.window > 0 ? f.window : DefaultWindow(longest);
  std::vector<Curve> curves;
  bool any_validation = false;
  for (size_t i = 0; i < groups.size(); ++i) {
    curves.push_back(MakeCurve(groups[i], kColors[i % std::size(kColors)], window, f));
    any_validation = any_validation || !curves.back().vx.empty();
  }
  // Every reference line of one metric ("success", "collision", "afe") onto `panel`.
  auto add_refs = [&](const std::string& metric, plot::Panel* panel) {
    for (size_t i = 0; i < baselines.size(); ++i) {
      const plot::Baseline& b = baselines[i];
      const double y = metric == "success"     ? b.success
                       : metric == "collision" ? b.collision
                       : metric == "afe"       ? b.afe
                                               : std::nan("");
      if (std::isfinite(y)) {
        panel->refs.push_back(
            plot::RefLine{b.label, kBaselineColors[i % std::size(kBaselineColors)], y});
      }
    }
  };
  plot::Figure fig;
  fig.title = f.title;
  fig.x_label = "training episode";
  fig.subtitle = "training curves: mean of the last " + std::to_string(window) + " episodes";
  bool banded = false;
  for (const Curve& c : curves) banded = banded || (c.seeds > 1 && f.band != "none");
  if (banded) fig.band_note = f.band == "ci95" ? "band: 95% CI of the mean over seeds"
                                               : "band: min–max over seeds";
  struct PanelSpec { const char* metric; const char* title; const char* y; bool percent; };
  const PanelSpec specs[] = {{"success", "Success rate", "success %", true},
                             {"collision", "Collision rate", "collision %", true},
                             {"return", "Extrinsic return (sum over robots)", "return", false},
                             {"afe", "Average formation error", "AFE (m)", false}};
  for (const PanelSpec& s : specs) {
    plot::Panel p{s.title, s.y, s.percent, {}, {}};
    for (const Curve& c : curves) {
      plot::Line l = LineOf(c, c.x, c.metric.at(s.metric), false);
      if (f.band == "none") l.band_lo.clear(), l.band_hi.clear();
      p.lines.push_back(std::move(l));
    }
    add_refs(s.metric, &p);
    fig.panels.push_back(std::move(p));
  }
  if (any_validation) {
    plot::Panel p{"Validation success (deterministic policy, validation seeds)", "success %",
                  true, {}, {}};
    for (const Curve& c : curves) {
      if (c.vx.empty()) continue;
      plot::Line l = LineOf(c, c.vx, c.validation, true);
      if (f.band == "none") l.band_lo.clear(), l.band_hi.clear();
      p.lines.push_back(std::move(l));
    }
    add_refs("success", &p);
    fig.panels.push_back(std::move(p));
  }
  CEMRRL_RETURN_IF_ERROR(WriteTextFile(f.out, plot::RenderSvg(fig)));
  spdlog::info("wrote {} ({} series, window {})", f.out, curves.size(), window);
  if (!f.csv.empty()) {
    CEMRRL_RETURN_IF_ERROR(WriteTextFile(f.csv, CsvOf(curves)));
    spdlog::info("wrote {}", f.csv);
  }
  return OkStatus();
}

std::function<int()> SetUp(CLI::App* sub) {
  auto f = std::make_shared<PlotFlags>();
  sub->add_option("runs", f->runs,
                  "Run folders (or their metrics.csv); LABEL=DIR1,DIR2,... draws those seeds "
                  "as one series named LABEL")
      ->required();
  sub->add_option("--out", f->out, "SVG file to write")->capture_default_str();
  sub->add_option("--csv", f->csv, "Also write the drawn moving averages as CSV");
  sub->add_option("--window", f->window,
                  "Moving-average window in episodes (default: about 1/50 of the longest run)");
  sub->add_flag("--separate", f->separate,
                "Draw every run alone (default: runs of one config, by config.pbtxt or by "
                "name without a -s<N> seed suffix, are one series)");
  sub->add_option("--band", f->band,
                  "Spread across seeds: minmax, ci95 (Student t; wide below 3 seeds) or none")
      ->capture_default_str();
  sub->add_option("--baseline", f->baselines,
                  "A reference: a success rate in %, or an eval CSV (cemrrl eval --baseline "
                  "--out DIR writes DIR/eval.csv; --oracle, --planner the same): a dashed line "
                  "per panel; repeat for several (the oracle, the planner, the baseline)");
  sub->add_option("--baseline-label", f->baseline_labels,
                  "Legend text of each --baseline, in the same order");
  sub->add_option("--title", f->title, "Figure title")->capture_default_str();
  return [f] {
    const Status s = Plot(*f);
    return s.ok() ? 0 : ReportError("plot", s);
  };
}

const CommandRegistrar kReg{"plot", "Draw learning curves of run folders as an SVG", &SetUp,
                            "cemrrl plot runs/ah-s1 runs/ah-s2 --baseline 85.2 --out curves.svg"};

}  // namespace
}  // namespace cemrrl::deploy
