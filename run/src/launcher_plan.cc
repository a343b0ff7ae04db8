#include "cemrrl/run/launcher_plan.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <sstream>

#include "cemrrl/idl/checkpoint.h"
#include "cemrrl/idl/config.h"
#include "cemrrl/learner/learner_checkpoint.h"
#include "cemrrl/learner/metrics_csv.h"
#include "cemrrl/idl/participant.h"
#include "cemrrl/idl/security.h"
#include "cemrrl/run/util.h"
#include "cemrrl/run/run_config.h"
#include "cemrrl/run/run_folder.h"

namespace cemrrl::run {
namespace fs = std::filesystem;
namespace {

std::string Absolute(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::absolute(path, ec);
  return ec ? path : p.lexically_normal().string();
}

// A relative DDS config path is looked up from the working directory, then from the config
// file's folder and its ancestors (deploy/configs/x.pbtxt names deploy/cyclonedds/...).
std::string FindRelative(const std::string& path, const std::string& config_path) {
  std::error_code ec;
  if (fs::path(path).is_absolute()) return fs::exists(path, ec) ? Absolute(path) : "";
  if (fs::exists(path, ec)) return Absolute(path);
  fs::path dir = fs::absolute(config_path, ec).parent_path();
  for (int up = 0; up < 4 && !dir.empty(); ++up, dir = dir.parent_path()) {
    if (fs::exists(dir / path, ec)) return (dir / path).lexically_normal().string();
  }
  return "";
}

// Priority: --dds-config, then $CEMRRL_DDS_CONFIG, then config.distributed.cyclone_config,
// then the built-in loopback XML written into the run folder.
Result<std::string> ChooseDdsConfig(const LaunchOptions& o, const proto::RunConfig& c,
                                    const std::string& run_dir, bool* write_builtin) {
  *write_builtin = false;
  const char* env = std::getenv("CEMRRL_DDS_CONFIG");
  std::string wanted = !o.dds_config.empty() ? o.dds_config : (env && *env ? env : "");
  if (wanted.rfind("file://", 0) == 0) wanted = wanted.substr(7);
  if (!wanted.empty()) {
    const std::string found = FindRelative(wanted, o.config_path);
    if (found.empty()) return NotFound("--dds-config '" + wanted + "': no such file");
    return found;
  }
  const std::string& named = c.distributed().cyclone_config();
  const std::string from_config = FindRelative(named, o.config_path);
  if (!from_config.empty()) return from_config;
  // Only the schema's default may be absent (an install without the source tree); a file
  // the user named must not silently become the built-in loopback configuration.
  if (named != proto::DistributedConfig().cyclone_config()) {
    return NotFound("distributed.cyclone_config '" + named + "': no such file");
  }
  *write_builtin = true;
  return Absolute(run_dir + "/cyclonedds.xml");
}

// The flags' own values first: a negative count given must not turn into the config's.
Status CheckFlagSigns(const LaunchOptions& o) {
  if (o.episodes && *o.episodes < 1) {
    return InvalidArgument("--episodes " + std::to_string(*o.episodes) + ": must be >= 1");
  }
  if (o.num_actors && *o.num_actors < 0) {
    return InvalidArgument("--actors " + std::to_string(*o.num_actors) + ": must be >= 0 (0 = none)");
  }
  if (o.domain_id && *o.domain_id < 0) {
    return InvalidArgument("--domain " + std::to_string(*o.domain_id) + ": must be in [0, 230]");
  }
  if (o.eval_episodes && *o.eval_episodes < 0) {
    return InvalidArgument("--eval-episodes " + std::to_string(*o.eval_episodes) +
                           ": must be >= 0 (0 = no evaluation)");
  }
  if (!(o.max_seconds >= 0)) {  // NaN too
    std::ostringstream v;
    v << o.max_seconds;
    return InvalidArgument("--max-seconds " + v.str() + ": must be >= 0 (0 = no limit)");
  }
  if (o.first_actor_id < 0) {
    return InvalidArgument("--first-actor-id " + std::to_string(o.first_actor_id) +
                           ": must be >= 0");
  }
  if (o.max_restarts < 0) {
    return InvalidArgument("--max-restarts " + std::to_string(o.max_restarts) + ": must be >= 0");
  }
  return OkStatus();
}

Status CheckOptions(const LaunchOptions& o, const proto::RunConfig& c, int actors) {
  if (o.config_path.empty()) return InvalidArgument("--config FILE is required");
  if (actors < 0 || actors > 60) {
    return InvalidArgument("number of actors " + std::to_string(actors) + ": must be in [0, 60]");
  }
  const int domain = o.domain_id.value_or(c.distributed().domain_id());
  if (domain < 0 || domain > 230) {
    return InvalidArgument("DDS domain id " + std::to_string(domain) + ": must be in [0, 230]");
  }
  if (actors == 0 && o.learners == LearnerLayout::kNone) {
    return InvalidArgument("nothing to start: no actors and --learners none");
  }
  return OkStatus();
}

std::vector<std::string> CommonArgs(const LaunchOptions& o, const LaunchPlan& p) {
  std::vector<std::string> a = {Absolute(o.self_exe), "", "--config", Absolute(o.config_path)};
  std::vector<std::string> sets = p.overrides;
  sets.push_back("distributed.domain_id=" + std::to_string(p.domain_id));
  sets.push_back("distributed.cyclone_config=" + p.dds_config);
  sets.push_back("distributed.num_actors=" + std::to_string(p.config.distributed().num_actors()));
  // Actors play their share of this and exit 0; the learners get --until-stopped instead, so
  // the launcher stops them (SIGTERM) after draining and they write the final checkpoint.
  sets.push_back("train.episodes=" + std::to_string(p.episodes));
  sets.push_back("train.checkpoint_dir=" + p.checkpoint_dir);
  if (!p.security_dir.empty()) sets.push_back("distributed.security.dir=" + p.security_dir);
  for (const std::string& s : sets) {
    a.push_back("--set");
    a.push_back(s);
  }
  return a;
}

// The newest checkpoint of `o.resume` with the wanted parts, read (and so checked) now.
Result<std::string> ResumeFile(const LaunchOptions& o, bool intrinsic, bool ac,
                               proto::Checkpoint* out) {
  Result<std::string> path = learner::FindLearnerCheckpoint(o.resume, intrinsic, ac);
  if (!path.ok()) return Status(path.status().code(), "--resume: " + path.status().message());
  Result<proto::Checkpoint> ck = idl::ReadCheckpoint(*path);
  if (!ck.ok()) return Status(ck.status().code(), "--resume: " + ck.status().message());
  const bool lacks_intrinsic = intrinsic && !learner::HasIntrinsicPart(*ck);
  if (lacks_intrinsic || (ac && !learner::HasActorCriticPart(*ck))) {
    return FailedPrecondition("--resume '" + *path + "': checkpoint of role '" + ck->role() +
                              "' lacks the " + (lacks_intrinsic ? "intrinsic" : "actor-critic") +
                              " learner's part");
  }
  *out = std::move(ck).value();
  return Absolute(*path);
}

// --resume: the learners' checkpoint files and the episodes already done, so the budget
// (the total) counts from there and the actors play only the rest.
Status PlanResume(const LaunchOptions& o, LaunchPlan* p) {
  if (o.learners == LearnerLayout::kNone) {
    return InvalidArgument("--resume: no learner is started here (--learners none); give "
                           "the remote learners `cemrrl learner --resume` instead");
  }
  const bool split = o.learners == LearnerLayout::kSplit;
  proto::Checkpoint ck;
  CEMRRL_ASSIGN_OR_RETURN(p->resume_ac, ResumeFile(o, !split, true, &ck));
  p->episodes_restored = std::max<int64_t>(0, learner::CheckpointCounter(ck, "episodes"));
  if (split) {
    proto::Checkpoint in;
    CEMRRL_ASSIGN_OR_RETURN(p->resume_intrinsic, ResumeFile(o, true, false, &in));
  } else {
    p->resume_intrinsic = p->resume_ac;
  }
  if (p->episodes_restored >= p->episodes) {
    return InvalidArgument("--resume: " + p->resume_ac + " already has " +
                           std::to_string(p->episodes_restored) + " episodes, the run's total "
                           "(--episodes / train.episodes) is " + std::to_string(p->episodes));
  }
  p->episodes -= p->episodes_restored;
  return OkStatus();
}

// --security / distributed.security.dir: every identity is checked now, so a bad folder is
// exit 2 naming the file before anything starts.
Status PlanSecurity(const LaunchOptions& o, LaunchPlan* p) {
  const std::string wanted = !o.security.empty() ? o.security : p->config.distributed().security().dir();
  if (wanted == "auto") {
    if (o.learners == LearnerLayout::kNone) {
      // A CA made here is trusted by nobody else: the learners elsewhere need the same one.
      return InvalidArgument("--security auto makes a CA for this launch only; with --learners "
                             "none give every host the run's folder (cemrrl security init)");
    }
    p->security_dir = p->run_dir + "/security";
    std::error_code ec;
    p->make_security = !fs::exists(p->security_dir + "/identity_ca.pem", ec);
  } else if (!wanted.empty()) {
    p->security_dir = Absolute(wanted);
  }
  p->config.mutable_distributed()->mutable_security()->set_dir(p->security_dir);
  if (p->security_dir.empty()) {
    if (idl::DdsConfigWantsSecurity("file://" + p->dds_config)) {
      return FailedPrecondition(p->dds_config + " enables DDS Security: give --security DIR "
                                "(made by `cemrrl security init --dir DIR`) or --security auto");
    }
    return OkStatus();
  }
  if (p->make_security) return OkStatus();
  const bool encrypt = p->config.distributed().security().encrypt();
  for (const char* id : idl::kSecurityIdentities) {
    CEMRRL_RETURN_IF_ERROR(idl::SecurityProperties({p->security_dir, id, encrypt}).status());
  }
  return OkStatus();
}

void AddChildren(const LaunchOptions& o, int actors, LaunchPlan* p) {
  std::vector<std::string> common = CommonArgs(o, *p);
  auto make = [&](const std::string& sub, std::vector<std::string> extra) {
    std::vector<std::string> argv = common;
    argv[1] = sub;
    argv.insert(argv.end(), extra.begin(), extra.end());
    argv.push_back("--run-id");
    argv.push_back(p->run_id);
    return argv;
  };
  auto learner = [&](const char* role, const std::string& resume) {
    // After CommonArgs' num_actors (this launch's share, for the actors' episode split):
    // the learners accept every host's actors.
    std::vector<std::string> extra = {
        "--set", "distributed.num_actors=" + std::to_string(p->cluster_actors),
        "--role", role, "--until-stopped", "--keep-checkpoints",
        std::to_string(o.keep_checkpoints)};
    if (!resume.empty()) extra.insert(extra.end(), {"--resume", resume});
    // The actor-critic side writes the learner half of metrics.csv (RunMonitor joins it).
    if (std::string(role) != "intrinsic") {
      extra.insert(extra.end(), {"--metrics", p->run_dir + "/learner_metrics.csv"});
    }
    return make("learner", extra);
  };
  if (o.learners == LearnerLayout::kBoth) {
    p->learners.push_back({"learner-both", false, -1, learner("both", p->resume_ac)});
  } else if (o.learners == LearnerLayout::kSplit) {
    p->learners.push_back(
        {"learner-intrinsic", false, -1, learner("intrinsic", p->resume_intrinsic)});
    p->learners.push_back({"learner-ac", false, -1, learner("actor-critic", p->resume_ac)});
  }
  for (int i = 0; i < actors; ++i) {
    const int id = o.first_actor_id + i;
    p->actors.push_back({"actor-" + std::to_string(id), true, id,
                         make("actor", {"--actor-id", std::to_string(id)})});
  }
}

}  // namespace

std::string DefaultRunId(const std::string& base) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y%m%d-%H%M%S", &tm);
  return base + "-" + buf + "-" + std::to_string(::getpid());
}

Result<LaunchPlan> MakeLaunchPlan(const LaunchOptions& o) {
  if (o.config_path.empty()) return InvalidArgument("--config FILE is required");
  CEMRRL_RETURN_IF_ERROR(CheckFlagSigns(o));
  LaunchPlan p;
  CEMRRL_ASSIGN_OR_RETURN(p.overrides, RunOverrides(o.algo, o.overrides));
  CEMRRL_ASSIGN_OR_RETURN(p.config, LoadRunConfig(o.config_path, "", p.overrides));
  const int actors = o.num_actors.value_or(p.config.distributed().num_actors());
  CEMRRL_RETURN_IF_ERROR(CheckOptions(o, p.config, actors));
  // Actor ids must be < distributed.num_actors in every process (the learners and the
  // monitor refuse the others): an id range beyond the config widens it. --actors sets this
  // launch's share, but never narrows the range the learners accept below the config's, which
  // a multi-host run sets for the whole cluster.
  const int id_end = o.first_actor_id + actors;
  p.cluster_actors = std::max(id_end, p.config.distributed().num_actors());
  if (o.num_actors.has_value() || id_end > p.config.distributed().num_actors()) {
    p.config.mutable_distributed()->set_num_actors(id_end);
  }
  // A resumed run folder is continued in place (same files, episode numbering going on);
  // any other existing run folder is refused, never mixed with this launch's files.
  const std::string resume_dir = o.resume.empty() ? "" : RunFolderOf(o.resume);
  if (!resume_dir.empty()) {
    p.run_id = fs::path(resume_dir).filename().string();
    if (!o.run_id.empty() && o.run_id != p.run_id) {
      return InvalidArgument("--run-id " + o.run_id + ": --resume continues run " + p.run_id +
                             " in " + resume_dir);
    }
    p.run_dir = resume_dir;
  } else {
    p.run_id = o.run_id.empty() ? DefaultRunId(p.config.run_id()) : o.run_id;
    p.run_dir = Absolute(o.runs_dir + "/" + p.run_id);
    CEMRRL_RETURN_IF_ERROR(CheckNewRunFolder(p.run_dir, "--run-id"));
  }
  p.resumed_in_place = !resume_dir.empty();
  p.config.set_run_id(p.run_id);
  p.log_dir = p.run_dir + "/logs";
  p.checkpoint_dir = p.run_dir + "/checkpoints";
  p.domain_id = static_cast<uint32_t>(o.domain_id.value_or(p.config.distributed().domain_id()));
  p.config.mutable_distributed()->set_domain_id(static_cast<int>(p.domain_id));
  p.episodes = o.episodes.value_or(p.config.train().episodes());
  if (p.episodes < 1) return InvalidArgument("--episodes must be >= 1, got " + std::to_string(p.episodes));
  p.config.mutable_train()->set_episodes(p.episodes);
  p.config.mutable_train()->set_checkpoint_dir(p.checkpoint_dir);
  p.config.mutable_train()->set_metrics_path(p.run_dir + "/metrics.csv");
  if (!o.resume.empty()) CEMRRL_RETURN_IF_ERROR(PlanResume(o, &p));
  p.eval_episodes = o.eval_episodes.value_or(static_cast<int>(p.config.eval().episodes()));
  CEMRRL_ASSIGN_OR_RETURN(p.dds_config,
                          ChooseDdsConfig(o, p.config, p.run_dir, &p.write_builtin_dds));
  p.config.mutable_distributed()->set_cyclone_config(p.dds_config);
  p.child_env = {"CYCLONEDDS_URI=file://" + p.dds_config, "CEMRRL_DDS_CONFIG=" + p.dds_config};
  CEMRRL_RETURN_IF_ERROR(PlanSecurity(o, &p));
  AddChildren(o, actors, &p);
  return p;
}

Status PrepareRunDir(const LaunchPlan& p) {
  std::error_code ec;
  fs::create_directories(p.log_dir, ec);
  if (ec) return Internal("cannot create '" + p.log_dir + "': " + ec.message());
  fs::create_directories(p.checkpoint_dir, ec);
  if (ec) return Internal("cannot create '" + p.checkpoint_dir + "': " + ec.message());
  if (p.make_security) {
    CEMRRL_RETURN_IF_ERROR(idl::CreateSecurityDir({p.security_dir}));
  }
  if (p.write_builtin_dds) {
    // $CEMRRL_DDS_CONFIG is unset on this path, so "" resolves to the built-in loopback XML.
    CEMRRL_RETURN_IF_ERROR(WriteTextFile(p.dds_config, idl::ResolveDdsConfig("")));
  }
  if (p.resumed_in_place) {
    // The learners restart from their checkpoint: rows of later episodes are rewound.
    CEMRRL_RETURN_IF_ERROR(
        learner::TruncateMetricsFrom(p.run_dir + "/metrics.csv", p.episodes_restored));
  }
  CEMRRL_RETURN_IF_ERROR(WriteResolvedConfig(p.run_dir, p.config));
  return WriteRunInfo(p.run_dir, "distributed", p.resumed_in_place);
}

}  // namespace cemrrl::run
