// Trained-policy evaluation from a checkpoint (issue "Learning in one process").
#include "eval_methods.h"

namespace cemrrl::deploy {

Result<EvalMethod> CheckpointMethod(const std::string& path) {
  return Unavailable("--checkpoint '" + path +
                     "': trained-policy evaluation is not available in this build yet");
}

}  // namespace cemrrl::deploy
