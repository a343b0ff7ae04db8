#include "episode_assembler.h"

#include "cemrrl/idl/bridge.h"

namespace cemrrl::run {

void EpisodeAssembler::Drop(Stream* s) {
  ++counters_.dropped_episodes;
  counters_.dropped_steps += static_cast<int64_t>(s->len);
  s->skip_episode = s->episode;
  s->open = false;
  s->len = 0;
}

bool EpisodeAssembler::Add(const idl::TransitionMsg& msg, AssembledEpisode* done) {
  const std::pair<uint32_t, uint32_t> key{msg.actor_id, msg.env_id};
  auto it = streams_.find(key);
  if (it == streams_.end()) {
    if (streams_.size() >= max_streams_) {
      ++counters_.refused_steps;
      return false;
    }
    it = streams_.emplace(key, Stream{}).first;
  }
  Stream& s = it->second;
  const uint32_t t = msg.step.t;
  if (t == 0) {
    if (s.open && s.ep.actor_instance == msg.actor_instance && msg.episode_id <= s.episode) {
      ++counters_.resent_restarts;  // its actor resends from an earlier step 0
      counters_.dropped_steps += static_cast<int64_t>(s.len);
    } else if (s.open) {
      Drop(&s);  // the previous episode never got its last step
    }
    s.open = true;
    s.episode = msg.episode_id;
    s.ep.actor_instance = msg.actor_instance;
    s.len = 0;
  } else if (!s.open || s.episode != msg.episode_id || t != s.len) {
    const bool already_dropped = !s.open && msg.episode_id == s.skip_episode;
    if (s.open) {
      Drop(&s);  // a gap or a foreign episode: this episode is broken
    } else if (!already_dropped) {
      ++counters_.dropped_episodes;  // joined mid-episode (or the stream restarted)
      s.skip_episode = msg.episode_id;
    }
    ++counters_.dropped_steps;
    return false;
  }
  // Append (recycling buffers of earlier episodes).
  if (s.ep.steps.size() <= s.len) {
    s.ep.steps.resize(s.len + 1);
    s.ep.infos.resize(s.len + 1);
  }
  idl::FromStepMsg(msg.step, &s.ep.steps[s.len]);
  s.ep.infos[s.len] = idl::InfoOf(msg);
  ++s.len;
  if (!msg.step.last()) return false;

  s.ep.steps.resize(s.len);
  s.ep.infos.resize(s.len);
  idl::FillNextObs(&s.ep.steps);
  std::swap(*done, s.ep);
  s.open = false;
  s.len = 0;
  ++counters_.episodes;
  return true;
}

size_t EpisodeAssembler::open_steps() const {
  size_t n = 0;
  for (const auto& [key, s] : streams_) n += s.open ? s.len : 0;
  return n;
}

}  // namespace cemrrl::run
