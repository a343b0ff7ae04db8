// SVG rendering of one episode in the style of the paper's trajectory figure (Fig.
// "Testing2"): green leader, orange and yellow followers, pedestrians as circles, a red
// star at the leader goal, one coloured trajectory per agent with time marks; on top, what
// a reader of a test episode asks first: where and between whom the collision was, and
// where the scripted pedestrian stopped or turned back. The legend lists exactly what is
// drawn. Pure string building: no I/O, no dependency on the world stepping.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cemrrl/sim/geometry.h"
#include "cemrrl/sim/world.h"

namespace cemrrl::sim {

// Positions of every agent at one instant (robots: leader 0, followers 1, 2).
struct EpisodeFrame {
  double time = 0.0;  // s
  std::vector<Vec2> robots;
  std::vector<Vec2> humans;
};

// Robot `robot` touched pedestrian `other` (or, when other_is_robot, robot `other`).
struct Contact {
  double time = 0.0;  // s: the end of the step in which it happened
  int robot = 0;
  int other = 0;
  bool other_is_robot = false;
  Vec2 point;         // where the two discs met, at their closest approach in the step
};

// A scenario's scripted pedestrian (sudden_stop, reversal: stop_ped / reverse_ped).
struct PedestrianEvent {
  enum class Kind { kStop, kReversal };
  Kind kind = Kind::kStop;
  int pedestrian = 0;
  double time = 0.0;  // s; not drawn when the episode ended before it
};

// An episode to draw: frames in time order; every frame has the same agent counts.
struct EpisodeRecord {
  std::vector<EpisodeFrame> frames;
  double robot_radius = 0.3;  // m
  double human_radius = 0.3;  // m
  Vec2 leader_goal;
  std::vector<Vec2> follower_goals;  // robots 1.. (empty: not drawn)
  // The title line: "<title> · <scenario> · seed <seed> · <outcome> · <note> · t = <end> s",
  // empty parts left out.
  std::string title;          // what drove the robots, e.g. "CEMRRL"
  std::string scenario;
  std::optional<uint64_t> seed;
  Outcome outcome = Outcome::kRunning;  // kRunning: not stated
  std::string note;           // e.g. "AFE 0.123 m"
  std::vector<Contact> contacts;
  std::vector<PedestrianEvent> events;
};

struct SvgOptions {
  double pixels_per_meter = 60.0;
  double margin = 1.0;          // m of empty space around the drawn content
  double label_every = 2.0;     // s between the small time numbers along trajectories
  int disc_count = 4;           // agent discs drawn at this many evenly spaced times
  double first_disc_opacity = 0.25;  // earliest disc; the last one is opaque
  bool grid = true;             // light 1 m grid with axis numbers every 2 m
};

// The whole SVG document. Non-finite positions are skipped (never written); an empty
// record gives a valid document with only the goal, legend and caption.
std::string RenderEpisodeSvg(const EpisodeRecord& record, const SvgOptions& options = {});

// Appends the state's positions and time as a frame. The first frame appended also takes
// leader_goal and the radii from the state (robots[0].goal, robots[0] / humans[0] radius).
void AppendFrame(const WorldState& state, EpisodeRecord* record);

// AppendFrame of the state after a step, plus the step's collisions (its hit bits) as
// contacts: each flagged robot with every agent its disc overlapped during the step, found
// from the previous frame and this one (the world moves agents in a straight line per step).
void AppendStep(const WorldState& state, const StepResult& step, EpisodeRecord* record);

// The model's scripted pedestrians (stop_ped at stop_at, reverse_ped at reverse_at) as events.
void AddScriptedEvents(const WorldModel& model, EpisodeRecord* record);

}  // namespace cemrrl::sim
