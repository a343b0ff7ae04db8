// The flags shared by `cemrrl actor` and `cemrrl learner` (the distributed processes).
#pragma once

#include <string>

#include "cemrrl/run/proc_common.h"

namespace CLI {
class App;
}

namespace cemrrl::deploy {

// Adds the flags of ProcFlags to `sub` (--config required); episodes_help says what
// --episodes counts for that process.
void AddProcFlags(CLI::App* sub, run::ProcFlags* flags, const std::string& episodes_help);

}  // namespace cemrrl::deploy
