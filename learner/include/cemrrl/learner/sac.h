// MultiRobotSac: per-robot SAC in CTDE (docs/behaviour.md §5.2) — MR-SAC, CEMRRL and the NF-EB ablation,
// which differ only in SacOptions::entropy_in_reward and the batch's r_int.
#pragma once

#include <array>
#include <functional>
#include <string>

#include "cemrrl/base/rng.h"
#include "cemrrl/learner/batch.h"
#include "cemrrl/learner/sac_losses.h"
#include "cemrrl/learner/sac_nets.h"
#include "cemrrl/learner/sac_options.h"
#include "cemrrl/nn/adam.h"
#include "cemrrl/nn/param_buffer.h"
#include "cemrrl/nn/policy.h"

namespace cemrrl::learner {

class MultiRobotSac {
 public:
  // Builds and initialises the 3 agents from options.seed (deterministic).
  explicit MultiRobotSac(SacOptions options);

  const SacOptions& options() const { return options_; }

  // One update per robot on the batch (B columns, layout of options.dims): next actions
  // a' from all current actors, then for each robot i: critic step, actor step (critic
  // frozen), temperature step (unless entropy_in_reward), Polyak target update. lr is the
  // Adam step size of all three; beta the intrinsic entropy coefficient (used only when
  // entropy_in_reward). Not thread-safe.
  // With clone.demo, the actor loss carries the behaviour-cloning term of CloneTerm.
  std::array<SacStats, kRobots> Update(const Batch& batch, double lr, double beta,
                                       const CloneTerm& clone = {});
  // One behaviour-cloning Adam step of every robot's actor on teacher pairs (pre-training:
  // critics, temperatures and the update count are untouched). Returns each robot's L_bc.
  std::array<double, kRobots> Clone(const DemoBatch& demo, double lr);

  // Robot i's networks (tests, weight export: agent(i).actor_params has nn::Policy's layout
  // for actor_config()).
  const SacAgent<float>& agent(int i) const { return agents_.at(i); }
  // FailedPrecondition naming the first robot and network whose parameters hold a NaN or
  // an infinity (a diverged update); OK otherwise.
  Status CheckFinite() const;
  SacAgent<float>& agent(int i) { return agents_.at(i); }
  const nn::ActorConfig& actor_config() const { return actor_config_; }
  // Last update's intermediates (target_q of the last robot, ...), for tests.
  const SacInputs<float>& inputs() const { return inputs_; }

  // Checkpoint hook: calls visit(name, params, adam) for every learned or tracked buffer:
  // "robot<i>.actor", "robot<i>.critic", "robot<i>.critic_target" (adam == nullptr) and
  // "robot<i>.log_alpha". Restoring = overwrite values / m / v / step in the callback.
  using StateVisitor =
      std::function<void(const std::string& name, nn::ParamBuffer<float>*, nn::Adam<float>*)>;
  void VisitState(const StateVisitor& visit);
  // The policy-noise RNG (part of the checkpoint).
  Rng* rng() { return &rng_; }
  int64_t updates() const { return updates_; }
  void set_updates(int64_t n) { updates_ = n; }

 private:
  SacStats UpdateRobot(int i, double lr, double beta, const CloneTerm& clone);

  SacOptions options_;
  nn::ActorConfig actor_config_;
  Rng rng_;
  std::array<SacAgent<float>, kRobots> agents_;
  SacInputs<float> inputs_;
  SacScratch<float> scratch_;
  int64_t updates_ = 0;
};

// Copies a Batch into the loss layout (stacked observations), resizing only on change.
void FillSacInputs(const Batch& batch, SacInputs<float>* in);

}  // namespace cemrrl::learner
