// The launcher's command-line flags, shared by `cemrrl launch` and the distributed
// `cemrrl train` (cmd_train.cc calls AddLaunchFlags, then RunDistributedTrain).
#pragma once

#include <CLI/CLI.hpp>

#include "cemrrl/run/launcher.h"

namespace cemrrl::deploy {

// Adds --config, --set, --algo, --episodes, --resume, --run-id, --runs-dir, --dds-config,
// --domain, --actors, --first-actor-id, --learners, --max-seconds, --max-restarts,
// --eval-episodes to `app`, writing into *options (which must outlive the parse). Without
// with_config_and_set, --config, --set, --algo, --episodes and --resume are the caller's
// (`train` has them, with its --inproc meanings).
void AddLaunchFlags(CLI::App* app, run::LaunchOptions* options, bool with_config_and_set = true);

}  // namespace cemrrl::deploy
