// What every `cemrrl train` run folder holds, whichever mode wrote it (README "Run folder"):
// the resolved config.pbtxt, run.txt (how, where and from which source it ran), metrics.csv
// (learner/metrics_csv.h), checkpoints/, summary.txt and eval.md / eval.csv. One place so
// `train --inproc` and the launcher cannot drift apart.
#pragma once

#include <optional>
#include <string>

#include "cemrrl/base/result.h"
#include "cemrrl/idl/messages.h"
#include "cemrrl/proto/config.pb.h"

namespace cemrrl::run {

// This process's argv, for run.txt (main sets it before any command runs).
void SetCommandLine(int argc, char** argv);
const std::string& CommandLine();

// A folder already holding a run is never written into without --resume: appending to its
// metrics.csv or overwriting its checkpoints would silently mix two runs. InvalidArgument
// naming the folder (exit 2).
Status CheckNewRunFolder(const std::string& dir, const std::string& flag);

// The run folder `resume` (a checkpoint file, a checkpoints/ folder or a run folder) belongs
// to: the folder holding config.pbtxt next to that checkpoints/; "" if none.
std::string RunFolderOf(const std::string& resume);

// `cemrrl config --resolved`'s text: every field, defaults included, and the scenario
// string's parameters as the simulator resolves them (comment lines: it loads again).
Result<std::string> ResolvedConfigText(const proto::RunConfig& config);
// <dir>/config.pbtxt with that text.
Status WriteResolvedConfig(const std::string& dir, const proto::RunConfig& config);

// <dir>/run.txt, key=value: command line, git describe, host, CPU, library versions and the
// start time. A resumed run keeps the first launch's lines and appends resume<k>.* ones.
Status WriteRunInfo(const std::string& dir, const std::string& mode, bool resumed);

// The final evaluation (config.eval, `episodes` per pedestrian count) of the newest
// checkpoint in checkpoint_dir (else `weights`): the table on stdout, eval.md and eval.csv
// in run_dir. A policy that cannot be evaluated is only reported. Returns the exit code.
int EvaluateIntoRunFolder(const proto::RunConfig& config, const std::string& checkpoint_dir,
                          const std::optional<idl::PolicyWeightsMsg>& weights, int episodes,
                          const std::string& run_dir, const std::string& command);

}  // namespace cemrrl::run
