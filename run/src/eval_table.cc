#include "cemrrl/run/eval_table.h"

#include <algorithm>
#include <map>
#include <utility>

#include <spdlog/spdlog.h>

#include "cemrrl/sim/scenario.h"
#include "cemrrl/run/util.h"

namespace cemrrl::run {

Result<std::vector<sim::WorldModel>> BuildEvalModels(const EvalSpec& spec) {
  std::vector<sim::WorldModel> models;
  for (int h : spec.humans) {
    const std::string full = WithScenarioParam(
        WithScenarioParam(spec.scenario, "humans=" + std::to_string(h)), "profile=" + spec.profile);
    Result<sim::WorldModel> made = sim::MakeScenario(full);
    if (!made.ok()) return InvalidArgument("scenario '" + full + "': " + made.status().message());
    models.push_back(*made);
  }
  return models;
}

Result<std::vector<sim::EvalRow>> PlayMethods(const EvalSpec& spec,
                                              const std::vector<sim::WorldModel>& models,
                                              std::vector<EvalMethod>& methods, bool progress,
                                              bool skip_unplayable) {
  std::vector<sim::EvalRow> rows;
  const int total = spec.episodes * static_cast<int>(spec.humans.size() * methods.size());
  int done_before = 0;
  ProgressLine line;
  for (EvalMethod& method : methods) {
    for (size_t i = 0; i < spec.humans.size(); ++i) {
      const int h = spec.humans[i];
      Result<EvalPolicy> made = method.make(models[i]);
      if (!made.ok() && skip_unplayable) {
        spdlog::warn("{} with {} pedestrians skipped: {}", method.name, h, made.status().message());
        done_before += spec.episodes;
        continue;
      }
      CEMRRL_RETURN_IF_ERROR(made.status());
      const EvalPolicy& policy = *made;
      const uint64_t seed = spec.seed + static_cast<uint64_t>(h) * sim::kEvalSeedsPerScenario;
      auto report = [&](int done, int) {
        const int all = done_before + done;
        const double rate = all / std::max(line.elapsed_seconds(), 1e-9);
        line.Update("eval " + method.name + " humans=" + std::to_string(h) + ": " +
                        std::to_string(all) + "/" + std::to_string(total) + " episodes, " +
                        FormatRate(rate) + " ep/s, ETA " + FormatDuration((total - all) / rate),
                    all == total);
      };
      const std::vector<sim::EpisodeMetrics> metrics =
          progress ? sim::RunEpisodes(models[i], spec.episodes, seed, policy, report)
                   : sim::RunEpisodes(models[i], spec.episodes, seed, policy);
      done_before += spec.episodes;
      rows.push_back(sim::Summarize(method.name, h, metrics));
    }
  }
  if (progress) line.Finish();
  return rows;
}

std::vector<sim::EvalRow> MeanOverSeeds(const std::vector<sim::EvalRow>& rows) {
  std::vector<std::pair<std::string, int>> order;
  std::map<std::pair<std::string, int>, std::vector<sim::EvalRow>> groups;
  for (const sim::EvalRow& r : rows) {
    const auto key = std::make_pair(r.method, r.humans);
    if (groups[key].empty()) order.push_back(key);
    groups[key].push_back(r);
  }
  std::vector<sim::EvalRow> out;
  for (const auto& key : order) {
    const std::vector<sim::EvalRow>& g = groups[key];
    out.push_back(g.size() >= 2 ? sim::AcrossSeeds(key.first, g) : g.front());
  }
  return out;
}

std::string ScenarioName(const std::string& spec) {
  const size_t open = spec.find('(');
  std::string name = spec.substr(0, open);
  while (!name.empty() && name.back() == ' ') name.pop_back();
  return name;
}

std::string EvalLegend(bool over_seeds) {
  std::string s =
      "success / collision / timeout: % of the test episodes; navigation time: mean time to "
      "the goal of the successful episodes; AFE: their mean formation error (followers' distance "
      "from their slots, m); – : no successful episode. ";
  s += over_seeds ? "A row over seeds is the mean of its seeds' figures, ± the 95 % CI across "
                    "seeds (Student t); other rows ± the 95 % CI over their episodes."
                  : "± : 95 % CI over the episodes.";
  return s + "\n";
}

}  // namespace cemrrl::run
