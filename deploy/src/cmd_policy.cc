// `cemrrl policy info FILE`: what an exported team policy is and what a robot must feed it,
// read through the inference library exactly as a robot loads it (so a file this command
// shows is a file the robot can load, and a file it refuses fails on the robot the same way).
#include <cstdio>
#include <optional>
#include <string>

#include "cemrrl/policy/team_policy.h"
#include "command.h"

namespace cemrrl::deploy {
namespace {

std::string Field(const policy::TeamPolicy& team, const std::string& key,
                  const std::string& absent = "-") {
  const auto it = team.header().find(key);
  return it == team.header().end() ? absent : it->second;
}

std::string Shapes(const std::vector<policy::Layer>& layers) {
  std::string s;
  for (const policy::Layer& l : layers) {
    s += (s.empty() ? "" : ", ") + std::to_string(l.in) + "x" + std::to_string(l.out);
  }
  return s;
}

void PrintInfo(const std::string& path, const policy::TeamPolicy& team) {
  std::printf("%s\n", path.c_str());
  std::printf("  algorithm    %s\n", Field(team, "algorithm").c_str());
  std::printf("  trained in   %s\n", Field(team, "scenario").c_str());
  std::printf("  version      format %s, observation spec %s, policy version %s\n",
              Field(team, "format_version").c_str(),
              Field(team, "observation_spec_version").c_str(),
              Field(team, "policy_version").c_str());
  std::printf("  source       %s\n", Field(team, "source").c_str());

  std::printf("\nnetworks (robot 0 leads; 1 and 2 follow)\n");
  for (int r = 0; r < policy::kRobots; ++r) {
    std::string encoder;
    if (team.attention()) {
      encoder = "attention encoder (model " + Field(team, "attention_model_dim") + ", heads " +
                Field(team, "attention_heads") + ", ffn " + Field(team, "attention_ffn_dim") +
                ") -> ";
    }
    std::printf("  robot %d      %sMLP %s, %s\n", r, encoder.c_str(), Shapes(team.layers(r)).c_str(),
                Field(team, "activation").c_str());
  }

  std::printf("\nwhat the robot feeds it (docs/observation.md)\n");
  if (team.attention()) {
    std::printf("  observation  %d self values, then one row of %d per agent it perceives "
                "(the other robots, then every pedestrian): %d + R * %d values, any R >= 1 "
                "(trained with %d values)\n",
                team.self_dim(), team.row_dim(), team.self_dim(), team.row_dim(),
                team.obs_dim());
  } else {
    std::printf("  observation  exactly %d values (nearest pedestrians: %s)\n", team.obs_dim(),
                Field(team, "nearest_pedestrians").c_str());
  }
  if (team.perception_filter() < 1.0) {
    std::printf("  perception   tracked estimates: gain %g, prediction %s, own velocity along "
                "its heading: %s\n",
                team.perception_filter(), team.tracker_prediction().c_str(),
                team.tracker_self_along_heading() ? "yes" : "no");
  } else {
    std::printf("  perception   the raw measurements (no tracker)\n");
  }
  if (team.residual_scale() > 0.0) {
    std::printf("  controller   residual: action = clip(controller + %g * output, -1, 1), the "
                "controller the ORCA formation controller on the robot's own perception "
                "(human margin %g m, full avoidance %s): call ActOnController\n",
                team.residual_scale(), team.controller_human_margin(),
                team.controller_full_avoidance() ? "yes" : "no");
  } else {
    std::printf("  controller   none: the output is the action (call Act)\n");
  }
  std::printf("  action       %s; v_max %s m/s, w_max %s rad/s, every %s s (%s)\n",
              Field(team, "action_mapping").c_str(), Field(team, "v_max").c_str(),
              Field(team, "w_max").c_str(), Field(team, "time_step").c_str(),
              Field(team, "kinematics").c_str());
}

std::function<int()> SetUp(CLI::App* sub) {
  auto path = std::make_shared<std::string>();
  auto header = std::make_shared<bool>(false);
  sub->require_subcommand(1, 1);
  CLI::App* info = sub->add_subcommand(
      "info", "Show a team policy file: its networks and what a robot must feed it");
  info->add_option("file", *path, "The policy file (cemrrl export --out)")->required();
  info->add_flag("--header", *header, "Also print every header field, one key=value a line");
  return [path, header]() {
    std::string error;
    const std::optional<policy::TeamPolicy> team = policy::TeamPolicy::Load(*path, &error);
    if (!team) {
      std::fprintf(stderr, "cemrrl policy info: %s\n", error.c_str());
      return 2;
    }
    PrintInfo(*path, *team);
    if (*header) {
      std::printf("\nheader\n");
      for (const auto& [key, value] : team->header()) {
        std::printf("  %s=%s\n", key.c_str(), value.c_str());
      }
    }
    return 0;
  };
}

const CommandRegistrar kReg{"policy", "Inspect an exported team policy file", &SetUp,
                            "cemrrl policy info deploy/policies/cemrrl-att-along-heading.policy"};

}  // namespace
}  // namespace cemrrl::deploy
