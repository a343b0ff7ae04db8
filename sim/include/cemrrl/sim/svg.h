// SVG rendering of one episode in the style of the paper's trajectory figure (Fig.
// "Testing2"): green leader, orange and yellow followers, pedestrians as circles, a red
// star at the leader goal, one coloured trajectory per agent with time marks.
// Pure string building: no I/O, no dependency on the world stepping.
#pragma once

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

// An episode to draw: frames in time order; every frame has the same agent counts.
struct EpisodeRecord {
  std::vector<EpisodeFrame> frames;
  double robot_radius = 0.3;  // m
  double human_radius = 0.3;  // m
  Vec2 leader_goal;
  std::string title;          // e.g. "CEMRRL, success"; the caption appends the time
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

}  // namespace cemrrl::sim
