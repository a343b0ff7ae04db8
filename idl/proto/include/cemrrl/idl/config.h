// Loading the run configuration (idl/proto/config.proto) from a text-format .pbtxt file with
// `--set a.b=value` overrides. Every error is one line naming the file, the line/column where
// known, and the field path, e.g.
//   "deploy/configs/x.pbtxt:12:3: no field named \"batchsize\" (field path sac.batchsize)".
// The CLI maps any non-OK Status from here to exit code 2.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "cemrrl/base/result.h"
#include "cemrrl/proto/config.pb.h"

namespace cemrrl::idl {

using proto::RunConfig;

// Reads and parses `path`, applies `overrides` in order ("a.b=value" or "--set a.b=value"),
// then ApplyProfileDefaults, then validates.
// Missing/unreadable file -> NotFound naming the path; parse, override or range errors ->
// InvalidArgument.
// A file a config names (eval.pretrained_policy) as a path that works from any working
// folder: unchanged when absolute or found from here; else found in the config file's folder
// or the nearest folder above it that holds it (deploy/policies/x.policy named in
// deploy/configs/y.pbtxt resolves against the repository); unchanged when found nowhere.
std::string ResolveNextToConfig(const std::string& file, const std::string& config_path);

Result<RunConfig> LoadConfig(const std::string& path,
                             std::span<const std::string> overrides = {});

// As LoadConfig, from text already in memory; `source` names it in messages.
Result<RunConfig> ParseConfig(std::string_view text, std::string_view source,
                              std::span<const std::string> overrides = {});

// Applies one "a.b.c=value" assignment: nested messages by name, enums by value name,
// bools true/false, repeated fields as a comma list (replacing the old contents).
// "scenario.K=V" sets (or replaces) parameter K of the scenario string instead, e.g.
// scenario.reward_success=25 turns "circle_crossing(humans=5)" into
// "circle_crossing(humans=5,reward_success=25)"; LoadConfig applies these after the other
// overrides and the profile's default scenario. The scenario itself is checked by the sim
// layer (MakeScenario), not here.
Status ApplyOverride(RunConfig* config, std::string_view assignment);

// The profile is a preset: every profile-dependent field left unset (proto2 has_x() false)
// takes the value of config->profile() (the schema defaults are the paper's; REFERENCE
// substitutes the reference values of docs/behaviour.md §7), and empty repeated fields get
// the profile's sizes.
// Fields written in the file or by --set always win.
void ApplyProfileDefaults(RunConfig* config);

// Semantic checks (batch > 0, 0 < gamma < 1, capacities >= batch, ...). Errors read
// "<source>: field <path>: <rule>, got <value>".
Status ValidateConfig(const RunConfig& config, std::string_view source);
// The part of ValidateConfig that concerns what the learners compute (every rule but the run
// id, evaluation, transport and memory ones): the one check behind learner::MakeTrainOptions,
// so a config built in code meets the same rules as one read from a file.
Status ValidateLearningConfig(const RunConfig& config, std::string_view source);

// Whether an algorithm reads pedestrians through the attention encoder (CEMRRL_ATT, MR_SAC_ATT,
// MR_ATT_RL), and whether it learns the intrinsic reward (CEMRRL, CEMRRL_ATT): the two
// properties validation, the learners and the method names all go by.
bool IsAttention(RunConfig::Algorithm a);
bool HasIntrinsic(RunConfig::Algorithm a);

// Text-format rendering (for logs and for writing the effective config of a run).
std::string ConfigToText(const RunConfig& config);

// As ConfigToText, with every singular field the config leaves unset written out at its
// schema default (`cemrrl config --resolved`): the whole effective configuration.
std::string ConfigToTextWithDefaults(const RunConfig& config);

}  // namespace cemrrl::idl
