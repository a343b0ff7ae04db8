// What `cemrrl plot` reads: run folders (metrics.csv of `train --inproc` or of the
// distributed launcher, and validation.csv when validation ran), grouped into the series of
// one configuration across seeds, and the baseline to compare with.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "cemrrl/base/result.h"

namespace cemrrl::deploy::plot {

// One run's per-episode outcome (in file order) and its validation points.
struct RunData {
  std::string dir;   // as given on the command line
  std::string name;  // the folder's name
  std::vector<double> success, collision;  // 0 or 1 per episode
  std::vector<double> ext_return;          // summed over the robots
  std::vector<double> afe;                 // m
  std::vector<double> validation_episode, validation_success;  // success in %
  int validation_humans = -1;                                  // -1: no validation.csv
  std::string config_key;  // the run's config.pbtxt without seed, ids and paths; "" if none
};

// `path`: a run folder, or a metrics.csv in one. Missing file, a row whose field count is
// not the header's, an unknown outcome or a number that does not parse: InvalidArgument or
// NotFound naming the file and line.
Result<RunData> LoadRun(const std::string& path);

struct RunGroup {
  std::string label;
  std::vector<RunData> runs;  // seeds of one configuration
};

// `specs`: "DIR" or "LABEL=DIR1,DIR2,...". A LABEL= spec is one group. With `group`, plain
// DIRs go into one group when their config.pbtxt agree but for seed, run id and paths, or,
// without a config.pbtxt, when their names agree after a seed suffix ("-s2", "_seed3").
Result<std::vector<RunGroup>> LoadGroups(const std::vector<std::string>& specs, bool group);

// Mean of the last `window` values at every index (fewer at the start).
std::vector<double> TrailingMean(const std::vector<double>& v, int window);

// What a horizontal baseline line stands for.
struct Baseline {
  std::string label;
  double success = std::numeric_limits<double>::quiet_NaN();  // %
  double collision = std::numeric_limits<double>::quiet_NaN();
  double afe = std::numeric_limits<double>::quiet_NaN();
};

// `spec`: a success rate in % ("85.2"), or an eval CSV (`cemrrl eval --out`: method, humans,
// success_pct, collision_pct, afe_m columns) whose row for `humans` (the first row when
// humans < 0 or no row matches) gives success, collision and AFE.
Result<Baseline> LoadBaseline(const std::string& spec, int humans);

}  // namespace cemrrl::deploy::plot
