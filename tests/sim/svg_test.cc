#include "cemrrl/sim/svg.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>

namespace cemrrl::sim {
namespace {

int Count(const std::string& s, const std::string& needle) {
  int n = 0;
  for (size_t pos = s.find(needle); pos != std::string::npos; pos = s.find(needle, pos + 1)) {
    ++n;
  }
  return n;
}

// A synthetic 10 s episode at Δt = 0.25: the leader drives (0, −4) → (0, 4) with the
// followers trailing, and `humans` pedestrians cross a 4 m circle to the antipodal point.
EpisodeRecord MakeRecord(int humans) {
  EpisodeRecord rec;
  rec.leader_goal = {0.0, 4.0};
  rec.title = "CEMRRL <test> & co, success";
  for (int s = 0; s <= 40; ++s) {
    const double t = 0.25 * s;
    const double u = t / 10.0;
    EpisodeFrame f;
    f.time = t;
    const Vec2 leader{0.6 * std::sin(std::numbers::pi * u), -4.0 + 8.0 * u};
    f.robots = {leader, leader + Vec2{1.5, -1.3229}, leader + Vec2{-1.5, -1.3229}};
    for (int j = 0; j < humans; ++j) {
      const Vec2 start = Rotate({4.0, 0.0}, 2.0 * std::numbers::pi * (j + 0.3) / humans);
      f.humans.push_back(start * (1.0 - 2.0 * u) + Vec2{0.4 * std::sin(5.0 * u + j), 0.0});
    }
    rec.frames.push_back(f);
  }
  return rec;
}

// Every number inside a quoted attribute value must parse and be finite.
bool AllAttributeNumbersFinite(const std::string& svg) {
  for (size_t q = svg.find('"'); q != std::string::npos; q = svg.find('"', q + 1)) {
    const size_t end = svg.find('"', q + 1);
    if (end == std::string::npos) return false;
    const std::string value = svg.substr(q + 1, end - q - 1);
    const char* p = value.c_str();
    while (*p != '\0') {
      char* next = nullptr;
      const double v = std::strtod(p, &next);
      if (next == p) {
        ++p;
        continue;
      }
      if (!std::isfinite(v)) return false;
      p = next;
    }
    q = end;
  }
  return true;
}

TEST(Svg, SyntheticEpisodeIsWellFormed) {
  const int humans = 5;
  const EpisodeRecord rec = MakeRecord(humans);
  SvgOptions opt;
  opt.grid = false;  // keeps axis numbers out of the text counts below
  const std::string svg = RenderEpisodeSvg(rec, opt);
  EXPECT_EQ(Count(svg, "<line"), 0);
  EXPECT_GT(Count(RenderEpisodeSvg(rec), "<line"), 10);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
  EXPECT_EQ(Count(svg, "<g"), Count(svg, "</g>"));
  // One trajectory per agent; discs at disc_count times per agent plus 4 legend circles.
  EXPECT_EQ(Count(svg, "<polyline"), 3 + humans);
  EXPECT_EQ(Count(svg, "<circle"), opt.disc_count * (3 + humans) + 4);
  // The goal star in the plot and in the legend.
  EXPECT_EQ(Count(svg, "class=\"goal\""), 2);
  for (const char* color : {"#2ca02c", "#ff7f0e", "#e6c000", "#d62728"}) {
    EXPECT_NE(svg.find(color), std::string::npos) << color;
  }
  // Time numbers every 2 s for t in (0, 10]: 2, 4, 6, 8, 10 per agent.
  EXPECT_EQ(Count(svg, ">10</text>"), 3 + humans);
  EXPECT_EQ(Count(svg, ">2</text>"), 3 + humans);
  // The caption carries the (escaped) title and the final time.
  EXPECT_NE(svg.find("CEMRRL &lt;test&gt; &amp; co, success"), std::string::npos);
  EXPECT_NE(svg.find("t = 10.00 s"), std::string::npos);
  EXPECT_TRUE(AllAttributeNumbersFinite(svg));
}

TEST(Svg, NonFinitePositionsAreSkipped) {
  EpisodeRecord rec = MakeRecord(2);
  rec.frames[7].humans[1] = {std::numeric_limits<double>::quiet_NaN(), 1.0};
  rec.frames[9].robots[0] = {std::numeric_limits<double>::infinity(), 0.0};
  const std::string svg = RenderEpisodeSvg(rec);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  EXPECT_TRUE(AllAttributeNumbersFinite(svg));
  EXPECT_EQ(Count(svg, "<polyline"), 5);
}

TEST(Svg, EmptyRecordStillRenders) {
  EpisodeRecord rec;
  rec.leader_goal = {1.0, 2.0};
  const std::string svg = RenderEpisodeSvg(rec);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(Count(svg, "<polyline"), 0);
  EXPECT_EQ(Count(svg, "class=\"goal\""), 2);
}

TEST(Svg, AppendFrameCopiesStateAndGoal) {
  WorldState state;
  for (int i = 0; i < kNumRobots; ++i) {
    state.robots[i].position = {1.0 * i, -4.0};
    state.robots[i].goal = {0.0, 4.0};
    state.robots[i].radius = 0.35;
  }
  state.humans.resize(2);
  state.humans[0].position = {2.0, 2.0};
  state.humans[1].position = {-1.0, 3.0};
  state.humans[0].radius = 0.25;
  state.time = 0.0;
  EpisodeRecord rec;
  AppendFrame(state, &rec);
  state.time = 0.25;
  state.humans[1].position = {-1.0, 2.75};
  AppendFrame(state, &rec);
  ASSERT_EQ(rec.frames.size(), 2u);
  EXPECT_EQ(rec.leader_goal, (Vec2{0.0, 4.0}));
  EXPECT_DOUBLE_EQ(rec.robot_radius, 0.35);
  EXPECT_DOUBLE_EQ(rec.human_radius, 0.25);
  EXPECT_DOUBLE_EQ(rec.frames[1].time, 0.25);
  ASSERT_EQ(rec.frames[1].robots.size(), 3u);
  EXPECT_EQ(rec.frames[1].robots[2], (Vec2{2.0, -4.0}));
  EXPECT_EQ(rec.frames[0].humans[1], (Vec2{-1.0, 3.0}));
  EXPECT_EQ(rec.frames[1].humans[1], (Vec2{-1.0, 2.75}));
}

// Writes the synthetic example when CEMRRL_SVG_OUT names a file (for looking at it).
TEST(Svg, OptionallyWritesExample) {
  const std::string svg = RenderEpisodeSvg(MakeRecord(5));
  if (const char* path = std::getenv("CEMRRL_SVG_OUT")) {
    std::ofstream(path) << svg;
  }
  EXPECT_GT(svg.size(), 1000u);
}

}  // namespace
}  // namespace cemrrl::sim
