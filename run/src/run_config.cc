#include "cemrrl/run/run_config.h"

#include <cctype>

#include "cemrrl/idl/config.h"
#include "cemrrl/learner/options.h"

namespace cemrrl::run {
namespace {

using proto::RunConfig;

constexpr AlgoName kAlgos[] = {
    {"cemrrl", RunConfig::CEMRRL, RunConfig::NONE},
    {"mr-sac", RunConfig::MR_SAC, RunConfig::NONE},
    {"cemrrl-att", RunConfig::CEMRRL_ATT, RunConfig::NONE},
    {"mr-sac-att", RunConfig::MR_SAC_ATT, RunConfig::NONE},
    {"mr-att-rl", RunConfig::MR_ATT_RL, RunConfig::NONE},
    {"eb-pe", RunConfig::CEMRRL, RunConfig::EB_PE},
    {"nf-pe", RunConfig::CEMRRL, RunConfig::NF_PE},
    {"nf-eb", RunConfig::CEMRRL, RunConfig::NF_EB},
};

// "MR_SAC" and "Mr-Sac" both read as "mr-sac".
std::string Normalized(std::string_view name) {
  std::string out;
  for (char c : name) {
    out.push_back(c == '_' ? '-' : static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  }
  return out;
}

}  // namespace

std::span<const AlgoName> AlgoNames() { return kAlgos; }

std::string AlgoChoices() {
  std::string out;
  for (const AlgoName& a : kAlgos) out += (out.empty() ? "" : ", ") + std::string(a.flag);
  return out;
}

Result<std::vector<std::string>> AlgoOverrides(std::string_view algo) {
  if (algo.empty()) return std::vector<std::string>{};
  const std::string wanted = Normalized(algo);
  for (const AlgoName& a : kAlgos) {
    if (wanted == a.flag) {
      return std::vector<std::string>{"algorithm=" + RunConfig::Algorithm_Name(a.algorithm),
                                      "ablation=" + RunConfig::Ablation_Name(a.ablation)};
    }
  }
  return InvalidArgument("--algo '" + std::string(algo) + "': valid: " + AlgoChoices());
}

std::string AlgoHelp() {
  return "Method (sets algorithm and ablation): " + AlgoChoices();
}

std::string AlgoFlagOf(const RunConfig& config) {
  for (const AlgoName& a : kAlgos) {
    if (a.algorithm == config.algorithm() && a.ablation == config.ablation()) return a.flag;
  }
  // An ablation of CEMRRL_ATT has no --algo name of its own.
  return Normalized(RunConfig::Algorithm_Name(config.algorithm()) + "_" +
                    RunConfig::Ablation_Name(config.ablation()));
}

Result<std::vector<std::string>> RunOverrides(std::string_view algo,
                                              std::span<const std::string> sets) {
  CEMRRL_ASSIGN_OR_RETURN(std::vector<std::string> out, AlgoOverrides(algo));
  out.insert(out.end(), sets.begin(), sets.end());
  return out;
}

Status CheckRunnable(const RunConfig& config) {
  return learner::MakeTrainOptions(config).status();
}

Result<RunConfig> LoadRunConfig(const std::string& path, std::string_view algo,
                                std::span<const std::string> sets) {
  CEMRRL_ASSIGN_OR_RETURN(std::vector<std::string> overrides, RunOverrides(algo, sets));
  CEMRRL_ASSIGN_OR_RETURN(RunConfig config, idl::LoadConfig(path, overrides));
  if (Status s = CheckRunnable(config); !s.ok()) return Status(s.code(), path + ": " + s.message());
  return config;
}

}  // namespace cemrrl::run
