// The learner process's episode assembler keeps state for at most max_streams (actor, env)
// streams: a flood of new ids beyond it is refused and counted, never stored, and the
// streams it already has keep assembling whole episodes.
#include <gtest/gtest.h>

#include <cstdint>

#include "cemrrl/idl/messages.h"
#include "episode_assembler.h"

namespace cemrrl::run {
namespace {

constexpr size_t kObs = 3 * 79, kJoint = 57;

idl::TransitionMsg Step(uint32_t actor, uint32_t env, uint64_t episode, uint32_t t, bool last) {
  idl::TransitionMsg m;
  m.actor_id = actor;
  m.env_id = env;
  m.episode_id = episode;
  m.step.t = t;
  m.step.obs.assign(kObs, 0.1f * static_cast<float>(t + 1));
  m.step.joint_obs.assign(kJoint, 0.2f);
  m.step.next_joint_obs.assign(kJoint, 0.3f);
  m.step.action.assign(6, 0.5f);
  m.step.log_prob.assign(3, -1.0f);
  m.step.reward_ext.assign(3, 0.0f);
  m.step.terminated = last;
  if (last) {
    m.step.outcome = idl::Outcome::kCollision;
    m.step.next_obs.assign(kObs, 0.4f);
  }
  return m;
}

TEST(EpisodeAssembler, NewStreamsBeyondTheCapAreRefusedWithoutState) {
  EpisodeAssembler a(2);
  AssembledEpisode done;
  EXPECT_FALSE(a.Add(Step(0, 0, 1, 0, false), &done));
  EXPECT_FALSE(a.Add(Step(0, 1, 1, 0, false), &done));
  EXPECT_EQ(a.streams(), 2u);
  EXPECT_FALSE(a.Add(Step(9, 9, 1, 0, false), &done));  // a third stream: refused
  EXPECT_EQ(a.streams(), 2u);
  EXPECT_EQ(a.counters().refused_steps, 1);
  EXPECT_EQ(a.open_steps(), 2u);
  // The streams it has are unaffected: stream (0, 0) completes its episode.
  EXPECT_FALSE(a.Add(Step(0, 0, 1, 1, false), &done));
  ASSERT_TRUE(a.Add(Step(0, 0, 1, 2, true), &done));
  EXPECT_EQ(done.steps.size(), 3u);
  EXPECT_EQ(a.counters().episodes, 1);
  EXPECT_EQ(a.counters().dropped_episodes, 0);
}

// An actor that resends starts again at step 0 of an episode no newer than its open one:
// that replaces the open episode without counting it dropped. The same from another actor
// process (a restarted actor numbering from 0 again) is a real loss and counted.
TEST(EpisodeAssembler, AResendRestartsTheOpenEpisodeWithoutADrop) {
  EpisodeAssembler a;
  AssembledEpisode done;
  auto step = [](uint64_t episode, uint32_t t, bool last, uint64_t instance) {
    idl::TransitionMsg m = Step(0, 0, episode, t, last);
    m.actor_instance = instance;
    return m;
  };
  EXPECT_FALSE(a.Add(step(5, 0, false, 7), &done));
  EXPECT_FALSE(a.Add(step(5, 1, false, 7), &done));
  // The resend: episode 4 whole, then 5 from step 0.
  EXPECT_FALSE(a.Add(step(4, 0, false, 7), &done));
  ASSERT_TRUE(a.Add(step(4, 1, true, 7), &done));
  EXPECT_EQ(done.actor_instance, 7u);
  EXPECT_EQ(done.steps.size(), 2u);
  EXPECT_FALSE(a.Add(step(5, 0, false, 7), &done));
  EXPECT_FALSE(a.Add(step(5, 1, false, 7), &done));
  ASSERT_TRUE(a.Add(step(5, 2, true, 7), &done));
  EXPECT_EQ(done.steps.size(), 3u);
  EXPECT_EQ(a.counters().dropped_episodes, 0);
  EXPECT_EQ(a.counters().resent_restarts, 1);
  // A new actor process on the stream: its step 0 drops the open episode of the old one.
  EXPECT_FALSE(a.Add(step(6, 0, false, 7), &done));
  EXPECT_FALSE(a.Add(step(0, 0, false, 8), &done));
  EXPECT_EQ(a.counters().dropped_episodes, 1);
  EXPECT_EQ(a.counters().resent_restarts, 1);
}

TEST(EpisodeAssembler, AFloodOfNewIdsStopsAtTheDefaultCap) {
  EpisodeAssembler a;
  ASSERT_EQ(a.max_streams(), EpisodeAssembler::kDefaultMaxStreams);
  AssembledEpisode done;
  constexpr uint32_t kFlood = 3 * EpisodeAssembler::kDefaultMaxStreams;  // bounded: ~12k steps
  idl::TransitionMsg m = Step(0, 0, 1, 0, false);
  for (uint32_t i = 0; i < kFlood; ++i) {
    m.actor_id = 1000 + i;
    EXPECT_FALSE(a.Add(m, &done));
  }
  EXPECT_EQ(a.streams(), EpisodeAssembler::kDefaultMaxStreams);
  EXPECT_EQ(a.counters().refused_steps,
            static_cast<int64_t>(kFlood - EpisodeAssembler::kDefaultMaxStreams));
  EXPECT_EQ(a.open_steps(), EpisodeAssembler::kDefaultMaxStreams);
}

}  // namespace
}  // namespace cemrrl::run
