// Throughput of Algorithm 1 in one process (InProcessTrainer) on the paper configuration
// (proto defaults = deploy/configs/paper.pbtxt: 5 pedestrians, 256-256 actor/critic, batch
// 256, one intrinsic update per step, one AC update per episode). Warm-up episodes run
// untimed; the timed part is `timed` episodes past warm-up. Counters: episodes/s, env
// steps/s, intrinsic and AC updates/s, and each part's share of the wall time.
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>
#include <vector>

#include "cemrrl/idl/config.h"
#include "cemrrl/run/inproc.h"

namespace cemrrl::run {

using learner::EpisodeReport;
namespace {

const char* kAlgorithms[] = {"CEMRRL", "MR_SAC", "CEMRRL_ATT"};

void BM_InProcessPaper(benchmark::State& state) {
  const std::string algorithm = kAlgorithms[state.range(0)];
  const int64_t timed = state.range(1);
  const std::vector<std::string> overrides = {"algorithm=" + algorithm};
  Result<proto::RunConfig> config = idl::ParseConfig("", "paper defaults", overrides);
  if (!config.ok()) {
    state.SkipWithError(config.status().ToString().c_str());
    return;
  }
  for (auto _ : state) {
    Result<std::unique_ptr<InProcessTrainer>> made = InProcessTrainer::Create(*config);
    if (!made.ok()) {
      state.SkipWithError(made.status().ToString().c_str());
      return;
    }
    InProcessTrainer& t = **made;
    t.Run(config->train().warmup_episodes());  // fill the replays, no updates
    double env = 0, score = 0, iupd = 0, ac = 0, steps = 0, ret = 0;
    const int64_t iu0 = t.intrinsic().counters().updates;
    const auto t0 = std::chrono::steady_clock::now();
    t.Run(timed, [&](const EpisodeReport& r) {
      env += r.env_seconds;
      score += r.score_seconds;
      iupd += r.intrinsic_update_seconds;
      ac += r.ac_seconds;
      steps += r.steps;
      ret += r.ext_return_sum;
    });
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(wall);
    const double iu = static_cast<double>(t.intrinsic().counters().updates - iu0);
    state.counters["episodes_per_s"] = static_cast<double>(timed) / wall;
    state.counters["env_steps_per_s"] = steps / wall;
    state.counters["intrinsic_updates_per_s"] = iu / wall;
    state.counters["ac_updates_per_s"] =
        static_cast<double>(timed * config->sac().ac_updates_per_episode()) / wall;
    state.counters["steps_per_episode"] = steps / static_cast<double>(timed);
    state.counters["ms_per_intrinsic_update"] = iu > 0 ? 1e3 * iupd / iu : 0.0;
    state.counters["ms_per_ac_update"] = 1e3 * ac / static_cast<double>(timed);
    state.counters["share_env_policy"] = env / wall;
    state.counters["share_intrinsic_score"] = score / wall;
    state.counters["share_intrinsic_update"] = iupd / wall;
    state.counters["share_ac_update"] = ac / wall;
    state.counters["mean_return"] = ret / static_cast<double>(timed);
  }
}

BENCHMARK(BM_InProcessPaper)
    ->ArgNames({"algo", "episodes"})
    ->Args({0, 50})   // CEMRRL
    ->Args({1, 50})   // MR-SAC
    ->Args({2, 10})   // CEMRRL-Att
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kSecond);

}  // namespace
}  // namespace cemrrl::run

BENCHMARK_MAIN();
