#include "cemrrl/run/launcher_summary.h"

#include <algorithm>
#include <sstream>

#include "cemrrl/run/util.h"

namespace cemrrl::run {

EpisodeAccount AccountEpisodes(const MonitorTotals& t, const std::vector<ProcessRecord>& processes) {
  EpisodeAccount a;
  for (const ProcessRecord& p : processes) a.rolled_back += p.rolled_back;
  a.reingested = t.reingested;
  a.rolled_back = std::max<int64_t>(0, a.rolled_back - a.reingested);
  a.known = t.joined;
  for (const auto& [actor, n] : t.episodes_by_actor) {
    EpisodeAccount::Stream& x = a.by_actor[actor];
    x.produced = n;
    const auto it = t.ingested_by_actor.find(actor);
    x.ingested = it == t.ingested_by_actor.end() ? 0 : it->second;
    x.lost = a.known ? std::max<int64_t>(0, x.produced - x.ingested) : 0;
    a.produced += x.produced;
    a.ingested += x.ingested;
    a.lost += x.lost;
  }
  a.unmatched_learner_rows = t.learner_rows_unmatched;
  return a;
}

std::string DescribeLoss(const EpisodeAccount& a) {
  if (!a.known || a.lost + a.rolled_back == 0) return "";
  std::string line;
  if (a.lost > 0) {
    line = std::to_string(a.lost) + " of " + std::to_string(a.produced) +
           " finished episodes never reached the actor-critic learner (";
    bool first = true;
    for (const auto& [actor, x] : a.by_actor) {
      if (x.lost == 0) continue;
      line += (first ? "" : ", ") + std::string("actor ") + std::to_string(actor) + ": " +
              std::to_string(x.lost);
      first = false;
    }
    line += ")";
  }
  if (a.rolled_back > 0) {
    line += (line.empty() ? "" : "; ") + std::to_string(a.rolled_back) +
            " ingested episode(s) were lost by learner restarts (after their last checkpoint)";
  }
  return line;
}

Status WriteRunSummary(const LaunchPlan& plan, const RunMonitor& monitor,
                       const std::vector<ProcessRecord>& processes,
                       const std::string& stop_reason, int exit_code) {
  const MonitorTotals& t = monitor.totals();
  std::ostringstream o;
  o << "run_id=" << plan.run_id << "\nstop_reason=" << stop_reason << "\nexit_code=" << exit_code
    << "\nelapsed_s=" << monitor.elapsed_seconds() << "\nepisodes=" << t.episodes
    << "\nenv_steps=" << t.env_steps << "\nsuccesses=" << t.successes
    << "\nfirst_policy_version=" << t.first_version
    << "\nmax_policy_version=" << t.max_stats_version
    << "\nnewest_policy_version=" << t.newest_version
    << "\nweights_received=" << t.weights_received
    << "\nmonitor_rejects=" << t.own_rejects.total()
    << "\nlearner_rejects=" << monitor.learner_rejects() << "\n";
  int restarts = 0;
  for (const ProcessRecord& p : processes) {
    restarts += p.restarts;
    o << "restarts." << p.name << "=" << p.restarts << "\npids." << p.name << "=";
    for (size_t i = 0; i < p.pids.size(); ++i) o << (i ? "," : "") << p.pids[i];
    o << "\n";
  }
  o << "restarts_total=" << restarts << "\n";
  const EpisodeAccount account = AccountEpisodes(t, processes);
  o << "episodes_produced=" << account.produced << "\n";
  if (account.known) {
    o << "episodes_ingested=" << account.ingested << "\nepisodes_lost=" << account.lost
      << "\nepisodes_rolled_back=" << account.rolled_back
      << "\nepisodes_reingested=" << account.reingested
      << "\nlearner_rows_unmatched=" << account.unmatched_learner_rows << "\n";
    for (const auto& [actor, x] : account.by_actor) {
      const std::string k = "stream.actor" + std::to_string(actor) + ".";
      o << k << "produced=" << x.produced << "\n" << k << "ingested=" << x.ingested << "\n"
        << k << "lost=" << x.lost << "\n";
    }
    for (const ProcessRecord& p : processes) {
      // A restarted process says how much it rolled back even when that is nothing.
      if (p.restarts > 0 || p.rolled_back > 0) {
        o << "rolled_back." << p.name << "=" << p.rolled_back << "\n";
      }
    }
  } else {
    o << "episodes_ingested=unknown\n";  // the learners run on another host
  }
  for (const auto& [actor, n] : t.episodes_by_actor) o << "episodes.actor" << actor << "=" << n << "\n";
  for (const auto& [actor, v] : t.max_version_by_actor) {
    o << "max_version.actor" << actor << "=" << v << "\n";
  }
  for (const auto& [key, s] : monitor.statuses()) {
    const std::string k = "status." + s.process_id + "." + std::to_string(s.pid) + ".";
    o << k << "role=" << s.role << "\n" << k << "steps=" << s.steps << "\n"
      << k << "updates=" << s.updates << "\n" << k << "policy_version=" << s.policy_version
      << "\n" << k << "episodes=" << s.episodes << "\n"
      << k << "dropped_episodes=" << s.dropped_episodes << "\n"
      << k << "rejects_total=" << s.rejects.total() << "\n";
    for (int c = 0; c < idl::kNumRejectCauses; ++c) {
      o << k << "rejects." << idl::RejectCauseName(static_cast<idl::RejectCause>(c)) << "="
        << s.rejects.by_cause[c] << "\n";
    }
  }
  return WriteTextFile(plan.run_dir + "/summary.txt", o.str());
}

}  // namespace cemrrl::run
