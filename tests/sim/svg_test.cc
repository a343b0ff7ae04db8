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
  // One trajectory per agent; discs at disc_count times per agent plus 6 legend circles (one
  // per robot, three for the pedestrians' colours).
  EXPECT_EQ(Count(svg, ">p4</text>"), 1);  // pedestrians numbered at their start
  EXPECT_EQ(Count(svg, "<polyline"), 3 + humans);
  EXPECT_EQ(Count(svg, "<circle"), opt.disc_count * (3 + humans) + 6);
  // The goal star in the plot and in the legend.
  EXPECT_EQ(Count(svg, "class=\"goal\""), 2);
  for (const char* color : {"#2ca02c", "#ff7f0e", "#e6c000", "#d62728"}) {
    EXPECT_NE(svg.find(color), std::string::npos) << color;
  }
  // Time numbers every 2 s for t in (0, 10]: 2, 4, 6, 8, 10 per agent.
  EXPECT_EQ(Count(svg, ">10</text>"), 3 + humans);
  EXPECT_EQ(Count(svg, ">2</text>"), 3 + humans);
  // The title line carries the (escaped) title and the final time.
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
  // The followers' goals, for their markers.
  ASSERT_EQ(rec.follower_goals.size(), 2u);
  EXPECT_EQ(rec.follower_goals[1], (Vec2{0.0, 4.0}));
}

TEST(Svg, AxesHaveUnitsTheLegendExplainsNumbersAndFadingAndFollowerGoalsAreDrawn) {
  EpisodeRecord rec = MakeRecord(2);
  rec.follower_goals = {{1.5, 2.7}, {-1.5, 2.7}};
  const std::string svg = RenderEpisodeSvg(rec);
  EXPECT_EQ(Count(svg, ">x (m)</text>"), 1u);
  EXPECT_EQ(Count(svg, ">y (m)</text>"), 1u);
  EXPECT_NE(svg.find("numbers on a path: time (s); discs fade from start to end"),
            std::string::npos);
  // Two on the canvas, one in the legend.
  EXPECT_EQ(Count(svg, "class=\"follower-goal\""), 3u);
  EXPECT_NE(svg.find(">follower goals</text>"), std::string::npos);
  EXPECT_TRUE(AllAttributeNumbersFinite(svg));
  rec.follower_goals.clear();
  const std::string none = RenderEpisodeSvg(rec);
  EXPECT_EQ(none.find("follower-goal"), std::string::npos);
}

TEST(Svg, CollisionIsMarkedWithWhoAndInTheLegend) {
  EpisodeRecord rec = MakeRecord(5);
  rec.title = "CEMRRL";
  rec.scenario = "circle_crossing(humans=5)";
  rec.seed = 42;
  rec.outcome = Outcome::kCollision;
  rec.contacts.push_back({5.0, 0, 3, false, {0.1, 0.2}});
  const std::string svg = RenderEpisodeSvg(rec);
  // One X in the plot, one in the legend, each under a white and a red stroke.
  EXPECT_EQ(Count(svg, "class=\"collision\""), 2);
  EXPECT_NE(svg.find(">collision</text>"), std::string::npos);
  EXPECT_NE(svg.find("leader \xc3\x97 p3, t = 5.00 s</text>"), std::string::npos);
  EXPECT_NE(svg.find("<title>CEMRRL \xc2\xb7 circle_crossing(humans=5) \xc2\xb7 seed 42 "
                     "\xc2\xb7 collision"),
            std::string::npos)
      << svg.substr(0, 600);
  EXPECT_TRUE(AllAttributeNumbersFinite(svg));

  EpisodeRecord robots = MakeRecord(0);
  robots.contacts.push_back({3.0, 1, 2, true, {0.0, -1.0}});
  EXPECT_NE(RenderEpisodeSvg(robots).find("follower 1 \xc3\x97 follower 2, t = 3.00 s"),
            std::string::npos);
}

TEST(Svg, NoCollisionNoMarkerNorLegendEntry) {
  EpisodeRecord rec = MakeRecord(5);
  rec.seed = 7;
  rec.outcome = Outcome::kSuccess;
  const std::string svg = RenderEpisodeSvg(rec);
  EXPECT_EQ(svg.find("class=\"collision"), std::string::npos);
  EXPECT_EQ(svg.find(">collision</text>"), std::string::npos);
  EXPECT_NE(svg.find("seed 7"), std::string::npos);
  EXPECT_NE(svg.find("success"), std::string::npos);
}

TEST(Svg, LegendListsOnlyWhatIsDrawn) {
  const std::string no_humans = RenderEpisodeSvg(MakeRecord(0));
  EXPECT_EQ(no_humans.find("pedestrians"), std::string::npos);
  EXPECT_NE(no_humans.find(">leader</text>"), std::string::npos);
  EXPECT_EQ(no_humans.find("pedestrian stops"), std::string::npos);
  EXPECT_NE(RenderEpisodeSvg(MakeRecord(2)).find(">pedestrians (p0, p1, ..., a colour each)</text>"),
            std::string::npos);
  EpisodeRecord empty;  // nothing but the goal star: the legend holds nothing else
  empty.leader_goal = {1.0, 2.0};
  const std::string goal_only = RenderEpisodeSvg(empty);
  EXPECT_EQ(goal_only.find(">leader</text>"), std::string::npos);
  EXPECT_NE(goal_only.find(">leader goal</text>"), std::string::npos);
}

TEST(Svg, ScriptedPedestrianIsMarkedWhereAndWhenItActs) {
  EpisodeRecord rec = MakeRecord(3);
  rec.events.push_back({PedestrianEvent::Kind::kStop, 1, 2.0});
  rec.events.push_back({PedestrianEvent::Kind::kReversal, 2, 4.1});
  const std::string svg = RenderEpisodeSvg(rec);
  EXPECT_EQ(Count(svg, "class=\"ped-stop\""), 2);      // plot and legend
  EXPECT_EQ(Count(svg, "class=\"ped-reversal\""), 2);
  EXPECT_NE(svg.find("p1 stops, t = 2 s</text>"), std::string::npos);
  EXPECT_NE(svg.find("p2 turns back, t = 4.1 s</text>"), std::string::npos);
  EXPECT_NE(svg.find(">pedestrian stops</text>"), std::string::npos);
  EXPECT_NE(svg.find(">pedestrian turns back</text>"), std::string::npos);
  // Drawn where pedestrian 1 was at t = 2 s (frame 8): moving it there by 0.5 m moves the
  // mark by 0.5 m · 60 px/m.
  auto mark_x = [](const std::string& text) {
    const size_t at = text.find("class=\"ped-stop\" x=\"");
    return at == std::string::npos ? -1.0 : std::atof(text.c_str() + at + 20);
  };
  EpisodeRecord moved = rec;
  moved.frames[8].humans[1].x += 0.5;
  EXPECT_NEAR(mark_x(RenderEpisodeSvg(moved)) - mark_x(svg), 30.0, 1e-6);

  // An episode over before its time: nothing drawn, nothing in the legend.
  EpisodeRecord late = MakeRecord(3);
  late.events.push_back({PedestrianEvent::Kind::kStop, 0, 50.0});
  const std::string none = RenderEpisodeSvg(late);
  EXPECT_EQ(none.find("ped-stop"), std::string::npos);
  EXPECT_EQ(none.find("pedestrian stops"), std::string::npos);
}

TEST(Svg, AppendStepFindsWhoTouchedWhomAndWhere) {
  WorldState state;
  for (int i = 0; i < kNumRobots; ++i) {
    state.robots[i].position = {4.0 * i, 0.0};
    state.robots[i].goal = {0.0, 4.0};
    state.robots[i].radius = 0.3;
  }
  state.humans.resize(3);
  for (int j = 0; j < 3; ++j) {
    state.humans[j].position = {-5.0, 3.0 * j};
    state.humans[j].radius = 0.3;
  }
  state.humans[2].position = {1.0, 0.0};  // pedestrian 2 stands 1 m right of the leader
  EpisodeRecord rec;
  AppendFrame(state, &rec);
  // The leader moves 0.8 m right: the discs (0.6 m apart at contact) overlap mid-step.
  state.time = 0.25;
  state.robots[0].position = {0.8, 0.0};
  StepResult step;
  step.hit_pedestrian = 1;  // bit 0: the leader
  AppendStep(state, step, &rec);
  ASSERT_EQ(rec.frames.size(), 2u);
  ASSERT_EQ(rec.contacts.size(), 1u);
  const Contact& c = rec.contacts[0];
  EXPECT_EQ(c.robot, 0);
  EXPECT_EQ(c.other, 2);
  EXPECT_FALSE(c.other_is_robot);
  EXPECT_DOUBLE_EQ(c.time, 0.25);
  // Closest approach at the step's end (0.2 m apart); contact half-way between the centres.
  EXPECT_NEAR(c.point.x, 0.9, 1e-9);
  EXPECT_NEAR(c.point.y, 0.0, 1e-9);

  // A step without hit bits adds no contact, even where discs overlap.
  state.time = 0.5;
  AppendStep(state, StepResult{}, &rec);
  EXPECT_EQ(rec.contacts.size(), 1u);
  EXPECT_EQ(rec.frames.size(), 3u);
}

TEST(Svg, ScriptedEventsComeFromTheModel) {
  WorldModel model;
  model.stop_ped = 0;
  model.stop_at = 2.0;
  EpisodeRecord rec;
  AddScriptedEvents(model, &rec);
  ASSERT_EQ(rec.events.size(), 1u);
  EXPECT_EQ(rec.events[0].kind, PedestrianEvent::Kind::kStop);
  EXPECT_EQ(rec.events[0].pedestrian, 0);
  EXPECT_DOUBLE_EQ(rec.events[0].time, 2.0);
}

// Writes the synthetic example, every mark included, when CEMRRL_SVG_OUT names a file (for
// looking at it).
TEST(Svg, OptionallyWritesExample) {
  EpisodeRecord rec = MakeRecord(5);
  rec.title = "synthetic";
  rec.seed = 1;
  rec.outcome = Outcome::kCollision;
  rec.events.push_back({PedestrianEvent::Kind::kStop, 1, 2.0});
  rec.events.push_back({PedestrianEvent::Kind::kReversal, 3, 3.0});
  rec.contacts.push_back({10.0, 0, 1, true, rec.frames.back().robots[0] + Vec2{0.75, -0.66}});
  rec.contacts.push_back({10.0, 0, 2, false, rec.frames.back().robots[0] + Vec2{0.2, 0.3}});
  const std::string svg = RenderEpisodeSvg(rec);
  if (const char* path = std::getenv("CEMRRL_SVG_OUT")) {
    std::ofstream(path) << svg;
  }
  EXPECT_GT(svg.size(), 1000u);
}

}  // namespace
}  // namespace cemrrl::sim
