#include "proc_flags.h"

#include <CLI/CLI.hpp>

#include "cemrrl/run/run_config.h"

namespace cemrrl::deploy {

void AddProcFlags(CLI::App* sub, run::ProcFlags* flags, const std::string& episodes_help) {
  sub->add_option("--config", flags->config, "Run configuration (.pbtxt)")->required();
  sub->add_option("--set", flags->sets, run::kSetHelp);
  sub->add_option("--run-id", flags->run_id, "Run id / DDS partition (default: config run_id)");
  sub->add_option("--episodes", flags->episodes, episodes_help);
  sub->add_flag("--until-stopped", flags->until_stopped,
                "No episode budget: run until SIGINT / SIGTERM (a launcher's processes)");
  sub->add_flag("--lockstep", flags->lockstep, "Same as --set distributed.lockstep=true");
  sub->add_option("--security", flags->security,
                  "DDS Security folder (cemrrl security init); same as --set "
                  "distributed.security.dir=DIR");
}

}  // namespace cemrrl::deploy
