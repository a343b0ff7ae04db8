#include "launcher_summary.h"

#include <sstream>

#include "cli_util.h"

namespace cemrrl::deploy {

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

}  // namespace cemrrl::deploy
