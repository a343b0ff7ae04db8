// Example: drive a simulated team with an exported policy, the way a robot's software would
// use the library — build each robot's observation (here from our simulator; on a robot from
// its own perception, in the layout of docs/observation.md), call Act, map the action to a
// command (docs/observation.md, "Actions"). Usage:
//   cemrrl-drive-team team.policy [scenario] [episodes] [seed]
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "cemrrl/policy/team_in_simulator.h"
#include "cemrrl/policy/team_policy.h"
#include "cemrrl/sim/env.h"
#include "cemrrl/sim/scenario.h"

namespace {

constexpr char kUsage[] =
    "usage: cemrrl-drive-team team.policy [scenario] [episodes] [seed]\n"
    "Drives a simulated team with an exported policy through the deployable library, the way\n"
    "a robot's software would, and prints each episode's outcome.\n"
    "  scenario  default circle_crossing(humans=5)\n"
    "  episodes  a whole number >= 1, default 10\n"
    "  seed      the first episode's seed, default 1 (episode k: seed + k)\n"
    "example: cemrrl-drive-team deploy/policies/cemrrl-att-along-heading.policy "
    "'circle_crossing(humans=7)' 20\n";

// A whole number in [min, max], or nullopt: "abc", "3x", "" and out-of-range values alike.
std::optional<unsigned long long> Whole(const char* text, unsigned long long min,
                                        unsigned long long max) {
  if (text[0] == '\0' || text[0] == '-' || text[0] == '+') return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (errno != 0 || *end != '\0' || v < min || v > max) return std::nullopt;
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  }
  if (argc < 2 || argc > 5) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  std::string error;
  std::optional<cemrrl::policy::TeamPolicy> team = cemrrl::policy::TeamPolicy::Load(argv[1], &error);
  if (!team) {
    std::fprintf(stderr, "error: %s\n", error.c_str());
    return 2;
  }
  const std::string spec = argc > 2 ? argv[2] : "circle_crossing(humans=5)";
  const std::optional<unsigned long long> episodes_arg =
      argc > 3 ? Whole(argv[3], 1, 1000000) : std::optional<unsigned long long>(10);
  if (!episodes_arg) {
    std::fprintf(stderr, "error: episodes '%s': must be a whole number in [1, 1000000]\n",
                 argv[3]);
    return 2;
  }
  const int episodes = static_cast<int>(*episodes_arg);
  const std::optional<unsigned long long> seed_arg =
      argc > 4 ? Whole(argv[4], 0, ~0ULL) : std::optional<unsigned long long>(1);
  if (!seed_arg) {
    std::fprintf(stderr, "error: seed '%s': must be a whole number >= 0\n", argv[4]);
    return 2;
  }
  const uint64_t seed = *seed_arg;
  cemrrl::Result<cemrrl::sim::WorldModel> model = cemrrl::sim::MakeScenario(spec);
  if (!model.ok()) {
    std::fprintf(stderr, "error: %s\n", model.status().ToString().c_str());
    return 2;
  }
  cemrrl::sim::Env env(*model, seed);
  // An attention policy reads every agent the robot perceives; an MLP one the K nearest.
  const int obs_dim = team->attention() ? env.attention_obs_dim() : env.mlp_obs_dim();
  if (!team->Reads(obs_dim)) {
    std::fprintf(stderr, "error: the scenario's observation has %d values, the policy reads %d\n",
                 obs_dim, team->obs_dim());
    return 2;
  }
  // Trained on tracked perceptions, the robot tracks what it perceives the same way; a
  // residual policy corrects the formation controller, which the robot runs itself on the same
  // estimates. A robot has its own perception stack and controller for these; here they are
  // the simulator's (docs/observation.md, "Tracking" and "Residual policies").
  cemrrl::Result<cemrrl::policy::TeamInSimulator> robots =
      cemrrl::policy::TeamInSimulator::For(*team, *model);
  if (!robots.ok()) {
    std::fprintf(stderr, "error: the policy's %s\n", robots.status().message().c_str());
    return 2;
  }
  std::vector<float> obs(obs_dim);
  int success = 0;
  for (int e = 0; e < episodes; ++e) {
    env.rng().Seed(seed + e);
    env.Reset();
    while (!env.done()) {
      cemrrl::sim::JointAction action{};
      for (int r = 0; r < cemrrl::policy::kRobots; ++r) {
        robots->View(env, r, obs);
        const std::array<float, 2> a = team->Act(r, obs);
        action[2 * r] = a[0];
        action[2 * r + 1] = a[1];
      }
      env.Step(robots->Executed(env, action));
    }
    const cemrrl::sim::EpisodeMetrics& m = env.metrics();
    success += m.outcome == cemrrl::sim::Outcome::kSuccess;
    std::printf("episode %d: %s after %.2f s, formation error %.3f m\n", e,
                cemrrl::sim::OutcomeName(m.outcome), m.nav_time, m.afe);
  }
  std::printf("%d of %d episodes reached the goal\n", success, episodes);
  return 0;
}
