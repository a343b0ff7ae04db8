// Episode → SVG (see svg.h). Outline: bounds → header (title, legend rows) → canvas
// transform → grid → trajectories → agent discs at a few times (fading in) → time numbers
// and pedestrian numbers → goal star and follower goals → scripted-pedestrian and collision
// markers → header.
#include "cemrrl/sim/svg.h"
#include "cemrrl/base/svg_text.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <numbers>

namespace cemrrl::sim {
namespace {

// The paper's figure: green leader, orange and yellow followers.
constexpr const char* kRobotColors[] = {"#2ca02c", "#ff7f0e", "#e6c000"};
// Pedestrians: greys and blues first, then further distinct hues (none green/orange).
constexpr const char* kHumanColors[] = {"#1f77b4", "#7f7f7f", "#4a6fa5", "#9467bd",
                                        "#17becf", "#5a5a8c", "#8c564b", "#e377c2",
                                        "#2f4f6f", "#a0a0b4"};
constexpr const char* kGoalColor = "#d62728";
// Darker than the goal star and outlined in white, so it reads on top of discs and lines.
constexpr const char* kCollisionColor = "#b00020";
constexpr const char* kEventColor = "#222222";
constexpr double kTitleLinePx = 18.0;
constexpr double kLegendRowPx = 22.0;
constexpr double kHeaderPadPx = 6.0;
constexpr double kBottomPx = 6.0;
// Sans-serif advance per character, for laying out text without a font engine.
constexpr double kCharPx12 = 6.8;
constexpr double kCharPx13 = 7.4;

// Agent k of a record: robots first (0 .. num_robots−1), then pedestrians.
struct AgentView {
  const EpisodeRecord& rec;
  size_t num_robots() const { return rec.frames.empty() ? 0 : rec.frames[0].robots.size(); }
  size_t num_humans() const { return rec.frames.empty() ? 0 : rec.frames[0].humans.size(); }
  size_t count() const { return num_robots() + num_humans(); }
  bool is_robot(size_t k) const { return k < num_robots(); }
  // False when frame f lacks agent k or its position is not finite.
  bool Position(size_t f, size_t k, Vec2* p) const {
    const EpisodeFrame& fr = rec.frames[f];
    const std::vector<Vec2>& v = is_robot(k) ? fr.robots : fr.humans;
    const size_t i = is_robot(k) ? k : k - num_robots();
    if (i >= v.size() || !IsFinite(v[i])) return false;
    *p = v[i];
    return true;
  }
  const char* Color(size_t k) const {
    if (is_robot(k)) return kRobotColors[std::min<size_t>(k, 2)];
    return kHumanColors[(k - num_robots()) % std::size(kHumanColors)];
  }
  double Radius(size_t k) const { return is_robot(k) ? rec.robot_radius : rec.human_radius; }
  bool EverDrawn(size_t k) const {
    Vec2 p;
    for (size_t f = 0; f < rec.frames.size(); ++f) {
      if (Position(f, k, &p)) return true;
    }
    return false;
  }
};

const char* RobotName(int i) {
  static constexpr const char* kNames[] = {"leader", "follower 1", "follower 2"};
  return i >= 0 && i < 3 ? kNames[i] : "robot";
}

// Where a scripted pedestrian was when its behaviour took effect (at the start of the first
// step at or after its time); false when the episode ended before such a step.
bool EventPosition(const AgentView& av, const PedestrianEvent& e, Vec2* p) {
  const size_t k = av.num_robots() + static_cast<size_t>(e.pedestrian);
  if (e.pedestrian < 0 || k >= av.count()) return false;
  for (size_t f = 0; f + 1 < av.rec.frames.size(); ++f) {
    if (av.rec.frames[f].time + 1e-6 >= e.time) return av.Position(f, k, p);
  }
  return false;
}

// What the figure draws beyond trajectories: the legend lists exactly these.
struct Drawn {
  std::vector<const Contact*> contacts;
  std::vector<std::pair<const PedestrianEvent*, Vec2>> events;
  bool any_stop = false, any_reversal = false;
};

Drawn WhatIsDrawn(const AgentView& av) {
  Drawn d;
  for (const Contact& c : av.rec.contacts) {
    if (IsFinite(c.point)) d.contacts.push_back(&c);
  }
  for (const PedestrianEvent& e : av.rec.events) {
    Vec2 p;
    if (!EventPosition(av, e, &p)) continue;
    d.events.emplace_back(&e, p);
    (e.kind == PedestrianEvent::Kind::kStop ? d.any_stop : d.any_reversal) = true;
  }
  return d;
}

// World metres → SVG pixels (y up in the world, down in SVG), below the header.
struct Canvas {
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0, ppm = 60;
  double top = 0;  // header height, px
  double X(double x) const { return (x - min_x) * ppm; }
  double Y(double y) const { return top + (max_y - y) * ppm; }
  double width() const { return (max_x - min_x) * ppm; }
  double height() const { return top + (max_y - min_y) * ppm + kBottomPx; }
};

Canvas MakeCanvas(const AgentView& av, const SvgOptions& opt) {
  Canvas c;
  double lo_x = av.rec.leader_goal.x, hi_x = lo_x, lo_y = av.rec.leader_goal.y, hi_y = lo_y;
  if (!IsFinite(av.rec.leader_goal)) lo_x = hi_x = lo_y = hi_y = 0.0;
  const double r = std::max(av.rec.robot_radius, av.rec.human_radius);
  Vec2 p;
  for (size_t f = 0; f < av.rec.frames.size(); ++f) {
    for (size_t k = 0; k < av.count(); ++k) {
      if (!av.Position(f, k, &p)) continue;
      lo_x = std::min(lo_x, p.x); hi_x = std::max(hi_x, p.x);
      lo_y = std::min(lo_y, p.y); hi_y = std::max(hi_y, p.y);
    }
  }
  for (const Vec2& g : av.rec.follower_goals) {
    if (!IsFinite(g)) continue;
    lo_x = std::min(lo_x, g.x); hi_x = std::max(hi_x, g.x);
    lo_y = std::min(lo_y, g.y); hi_y = std::max(hi_y, g.y);
  }
  const double pad = r + opt.margin;
  // Round outwards to whole metres so the grid lines fall on the frame.
  c.min_x = std::floor(lo_x - pad); c.max_x = std::ceil(hi_x + pad);
  c.min_y = std::floor(lo_y - pad); c.max_y = std::ceil(hi_y + pad);
  c.ppm = opt.pixels_per_meter;
  return c;
}

void DrawGrid(const Canvas& c, std::string* out) {
  Appendf(out, "<g stroke=\"#e8e8e8\" stroke-width=\"1\">\n");
  for (double x = c.min_x; x <= c.max_x + 1e-9; x += 1.0) {
    Appendf(out, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"/>\n", c.X(x),
            c.Y(c.max_y), c.X(x), c.Y(c.min_y));
  }
  for (double y = c.min_y; y <= c.max_y + 1e-9; y += 1.0) {
    Appendf(out, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"/>\n", c.X(c.min_x),
            c.Y(y), c.X(c.max_x), c.Y(y));
  }
  Appendf(out, "</g>\n<g font-size=\"9\" fill=\"#999999\" font-family=\"sans-serif\">\n");
  // Axis numbers every 2 m along the bottom and left edges.
  for (double x = c.min_x; x <= c.max_x + 1e-9; x += 1.0) {
    if (std::fmod(std::abs(x), 2.0) > 1e-9) continue;
    Appendf(out, "<text x=\"%.2f\" y=\"%.2f\">%g</text>\n", c.X(x) + 2, c.Y(c.min_y) - 3, x);
  }
  // y numbers sit just below their line (the top one would run into the legend).
  for (double y = c.min_y + 1.0; y <= c.max_y + 1e-9; y += 1.0) {
    if (std::fmod(std::abs(y), 2.0) > 1e-9) continue;
    Appendf(out, "<text x=\"%.2f\" y=\"%.2f\">%g</text>\n", c.X(c.min_x) + 2, c.Y(y) + 10, y);
  }
  // The axes' unit, once each: at the bottom right for x, under the top edge for y.
  Appendf(out, "<text class=\"axis-unit\" x=\"%.2f\" y=\"%.2f\" text-anchor=\"end\">x (m)</text>\n",
          c.X(c.max_x) - 3, c.Y(c.min_y) - 3);
  Appendf(out, "<text class=\"axis-unit\" x=\"%.2f\" y=\"%.2f\">y (m)</text>\n", c.X(c.min_x) + 14,
          c.Y(c.max_y) + 10);
  Appendf(out, "</g>\n");
}

void DrawTrajectories(const AgentView& av, const Canvas& c, std::string* out) {
  Vec2 p;
  for (size_t k = 0; k < av.count(); ++k) {
    Appendf(out, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"%.1f\" points=\"",
            av.Color(k), av.is_robot(k) ? 2.0 : 1.5);
    for (size_t f = 0; f < av.rec.frames.size(); ++f) {
      if (av.Position(f, k, &p)) Appendf(out, "%.2f,%.2f ", c.X(p.x), c.Y(p.y));
    }
    Appendf(out, "\"/>\n");
  }
}

// Frame indices at which discs are drawn: disc_count evenly spaced, the last frame last.
std::vector<size_t> DiscFrames(size_t num_frames, int disc_count) {
  std::vector<size_t> idx;
  if (num_frames == 0 || disc_count <= 0) return idx;
  const int n = std::min<int>(disc_count, static_cast<int>(num_frames));
  for (int m = 0; m < n; ++m) {
    const double s = n == 1 ? 1.0 : static_cast<double>(m) / (n - 1);
    idx.push_back(static_cast<size_t>(std::lround(s * static_cast<double>(num_frames - 1))));
  }
  return idx;
}

void DrawDiscs(const AgentView& av, const Canvas& c, const SvgOptions& opt, std::string* out) {
  const std::vector<size_t> idx = DiscFrames(av.rec.frames.size(), opt.disc_count);
  Vec2 p;
  for (size_t m = 0; m < idx.size(); ++m) {
    // Fade in: early positions are faint, the final one opaque.
    const double s = idx.size() == 1 ? 1.0 : static_cast<double>(m) / (idx.size() - 1);
    const double opacity = opt.first_disc_opacity + (1.0 - opt.first_disc_opacity) * s;
    for (size_t k = 0; k < av.count(); ++k) {
      if (!av.Position(idx[m], k, &p)) continue;
      const double r = av.Radius(k) * c.ppm;
      if (av.is_robot(k)) {
        Appendf(out, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.2f\" fill=\"%s\" stroke=\"#333333\" "
                "stroke-width=\"0.8\" opacity=\"%.2f\"/>\n", c.X(p.x), c.Y(p.y), r, av.Color(k),
                opacity);
      } else {
        Appendf(out, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%.2f\" fill=\"white\" "
                "fill-opacity=\"0.6\" stroke=\"%s\" stroke-width=\"1.5\" opacity=\"%.2f\"/>\n",
                c.X(p.x), c.Y(p.y), r, av.Color(k), opacity);
      }
    }
  }
}

// Small numbers (seconds) next to each agent every label_every seconds, t > 0. An agent
// that has not moved since its last number (a stopped pedestrian, a waiting robot) gets no
// new one: it would be printed over the last.
void DrawTimeLabels(const AgentView& av, const Canvas& c, const SvgOptions& opt,
                    std::string* out) {
  if (opt.label_every <= 0.0) return;
  Appendf(out, "<g font-size=\"10\" font-family=\"sans-serif\">\n");
  Vec2 p;
  for (size_t k = 0; k < av.count(); ++k) {
    double next = opt.label_every;
    std::optional<Vec2> last;
    for (size_t f = 0; f < av.rec.frames.size(); ++f) {
      const double t = av.rec.frames[f].time;
      if (t + 1e-9 < next) continue;
      while (next <= t + 1e-9) next += opt.label_every;
      if (!av.Position(f, k, &p)) continue;
      if (last && Norm(p - *last) * c.ppm < 8.0) continue;
      last = p;
      const double off = av.Radius(k) * c.ppm * 0.75 + 2.0;
      Appendf(out, "<text x=\"%.2f\" y=\"%.2f\" fill=\"%s\">%g</text>\n", c.X(p.x) + off,
              c.Y(p.y) - off, av.Color(k), next - opt.label_every);
    }
  }
  Appendf(out, "</g>\n");
}

// A five-pointed star of outer radius `r` px centred at (cx, cy).
void DrawStarAt(double cx, double cy, double r, std::string* out) {
  Appendf(out, "<polygon class=\"goal\" fill=\"%s\" stroke=\"#7a1010\" stroke-width=\"0.8\" "
          "points=\"", kGoalColor);
  for (int i = 0; i < 10; ++i) {
    const double a = std::numbers::pi / 2 + i * std::numbers::pi / 5;
    const double rr = i % 2 == 0 ? r : r * 0.42;
    Appendf(out, "%.2f,%.2f ", cx + rr * std::cos(a), cy - rr * std::sin(a));
  }
  Appendf(out, "\"/>\n");
}

// The title's parts, joined by " · "; wrapped between parts to fit the width.
std::vector<std::string> TitleLines(const EpisodeRecord& rec, double width) {
  std::vector<std::string> parts;
  if (!rec.title.empty()) parts.push_back(rec.title);
  if (!rec.scenario.empty()) parts.push_back(rec.scenario);
  if (rec.seed) parts.push_back("seed " + std::to_string(*rec.seed));
  if (rec.outcome != Outcome::kRunning) parts.push_back(OutcomeName(rec.outcome));
  if (!rec.note.empty()) parts.push_back(rec.note);
  char t[48];
  std::snprintf(t, sizeof(t), "t = %.2f s", rec.frames.empty() ? 0.0 : rec.frames.back().time);
  parts.push_back(t);
  std::vector<std::string> lines{""};
  for (const std::string& part : parts) {
    const std::string joined = lines.back().empty() ? part : lines.back() + " \xc2\xb7 " + part;
    if (!lines.back().empty() && static_cast<double>(joined.size()) * kCharPx13 > width - 16) {
      lines.push_back(part);
    } else {
      lines.back() = joined;
    }
  }
  return lines;
}

enum class Symbol { kRobot, kPedestrian, kGoal, kFollowerGoal, kCollision, kStop, kReversal, kNote };

struct LegendItem {
  Symbol symbol;
  std::string label;
  const char* color = "";
  double x = 0, y = 0;  // symbol centre, px (set by the layout)
};

std::vector<LegendItem> LegendItems(const AgentView& av, const Drawn& d) {
  std::vector<LegendItem> items;
  for (size_t k = 0; k < av.num_robots(); ++k) {
    if (av.EverDrawn(k)) items.push_back({Symbol::kRobot, RobotName(static_cast<int>(k)), av.Color(k)});
  }
  for (size_t k = av.num_robots(); k < av.count(); ++k) {
    if (!av.EverDrawn(k)) continue;
    items.push_back({Symbol::kPedestrian, "pedestrians (p0, p1, ..., a colour each)",
                     kHumanColors[1]});
    break;
  }
  if (IsFinite(av.rec.leader_goal)) items.push_back({Symbol::kGoal, "leader goal", kGoalColor});
  for (const Vec2& g : av.rec.follower_goals) {
    if (!IsFinite(g)) continue;
    items.push_back({Symbol::kFollowerGoal, "follower goals", kRobotColors[1]});
    break;
  }
  if (!d.contacts.empty()) items.push_back({Symbol::kCollision, "collision", kCollisionColor});
  if (d.any_stop) items.push_back({Symbol::kStop, "pedestrian stops", kEventColor});
  if (d.any_reversal) items.push_back({Symbol::kReversal, "pedestrian turns back", kEventColor});
  if (av.count() > 0 && av.rec.frames.size() > 1) {
    items.push_back({Symbol::kNote, "numbers on a path: time (s); discs fade from start to end",
                     "#555555"});
  }
  return items;
}

// Rows of legend items left to right, a new row when the next would not fit; returns the
// number of rows.
int LayOutLegend(std::vector<LegendItem>& items, double width, double first_row_y) {
  double x = 12.0;
  int rows = items.empty() ? 0 : 1;
  for (LegendItem& it : items) {
    const double w = (it.symbol == Symbol::kNote ? 12.0 : 24.0) +
                     kCharPx12 * static_cast<double>(it.label.size());
    if (x > 12.0 && x + w > width) {
      x = 12.0;
      ++rows;
    }
    it.x = x;
    it.y = first_row_y + (rows - 1) * kLegendRowPx;
    x += w;
  }
  return rows;
}

// A follower's goal: a hollow diamond in its colour.
void DrawFollowerGoal(double cx, double cy, double h, const char* color, std::string* out) {
  Appendf(out, "<polygon class=\"follower-goal\" points=\"%.2f,%.2f %.2f,%.2f %.2f,%.2f "
          "%.2f,%.2f\" fill=\"white\" fill-opacity=\"0.7\" stroke=\"%s\" stroke-width=\"2\"/>\n",
          cx, cy - h, cx + h, cy, cx, cy + h, cx - h, cy, color);
}

// The collision mark: a red X (white underlay so it stays visible on any colour).
void DrawCross(double cx, double cy, double h, std::string* out) {
  Appendf(out, "<g class=\"collision\" stroke-linecap=\"round\">\n");
  for (const auto& [stroke, w] : {std::pair{"white", 5.5}, std::pair{kCollisionColor, 3.0}}) {
    Appendf(out, "<path d=\"M%.2f %.2fL%.2f %.2fM%.2f %.2fL%.2f %.2f\" stroke=\"%s\" "
            "stroke-width=\"%.1f\" fill=\"none\"/>\n", cx - h, cy - h, cx + h, cy + h, cx - h,
            cy + h, cx + h, cy - h, stroke, w);
  }
  Appendf(out, "</g>\n");
}

// Stop: a square; turning back: a diamond. Dark on a white ring so they read on a trajectory.
void DrawEventMark(PedestrianEvent::Kind kind, double cx, double cy, double h, std::string* out) {
  if (kind == PedestrianEvent::Kind::kStop) {
    Appendf(out, "<rect class=\"ped-stop\" x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" "
            "fill=\"%s\" stroke=\"white\" stroke-width=\"1.5\"/>\n", cx - h, cy - h, 2 * h, 2 * h,
            kEventColor);
  } else {
    Appendf(out, "<polygon class=\"ped-reversal\" points=\"%.2f,%.2f %.2f,%.2f %.2f,%.2f "
            "%.2f,%.2f\" fill=\"%s\" stroke=\"white\" stroke-width=\"1.5\"/>\n", cx, cy - 1.3 * h,
            cx + 1.3 * h, cy, cx, cy + 1.3 * h, cx - 1.3 * h, cy, kEventColor);
  }
}

void DrawLegendItem(const LegendItem& it, std::string* out) {
  switch (it.symbol) {
    case Symbol::kRobot:
      Appendf(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"6\" fill=\"%s\" stroke=\"#333333\" "
              "stroke-width=\"1.2\"/>\n", it.x, it.y, it.color);
      break;
    case Symbol::kPedestrian:
      // Three of the pedestrians' colours, as the figure gives each its own.
      for (int i = 0; i < 3; ++i) {
        Appendf(out, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"white\" stroke=\"%s\" "
                "stroke-width=\"1.5\"/>\n", it.x - 4 + 4 * i, it.y, kHumanColors[i * 3]);
      }
      break;
    case Symbol::kGoal: DrawStarAt(it.x, it.y, 8, out); break;
    case Symbol::kFollowerGoal: DrawFollowerGoal(it.x, it.y, 6, it.color, out); break;
    case Symbol::kNote:
      Appendf(out, "<text x=\"%.1f\" y=\"%.1f\" fill=\"%s\" font-style=\"italic\">", it.x - 6,
              it.y + 4, it.color);
      out->append(EscapeXml(it.label));
      out->append("</text>\n");
      return;
    case Symbol::kCollision: DrawCross(it.x, it.y, 5, out); break;
    case Symbol::kStop: DrawEventMark(PedestrianEvent::Kind::kStop, it.x, it.y, 5, out); break;
    case Symbol::kReversal:
      DrawEventMark(PedestrianEvent::Kind::kReversal, it.x, it.y, 5, out);
      break;
  }
  Appendf(out, "<text x=\"%.1f\" y=\"%.1f\">", it.x + 11, it.y + 4);
  out->append(EscapeXml(it.label));
  out->append("</text>\n");
}

// A label with a white halo (readable over lines), to the right of (x, y) or, near the
// right edge, to its left.
void DrawLabel(const Canvas& c, double x, double y, const std::string& text, const char* color,
               const char* css_class, std::string* out) {
  const double w = kCharPx12 * static_cast<double>(text.size());
  const bool left = x + 12 + w > c.width() - 4;
  Appendf(out, "<text class=\"%s\" x=\"%.2f\" y=\"%.2f\" fill=\"%s\" stroke=\"white\" "
          "stroke-width=\"3\" paint-order=\"stroke\" stroke-linejoin=\"round\" "
          "text-anchor=\"%s\">", css_class, left ? x - 12 : x + 12, y, color,
          left ? "end" : "start");
  out->append(EscapeXml(text));
  out->append("</text>\n");
}

std::string OtherName(const Contact& k) {
  if (k.other_is_robot) return RobotName(k.other);
  std::string name = "p";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "p" + …
  name += std::to_string(k.other);
  return name;
}

void DrawMarkers(const Drawn& d, const Canvas& c, std::string* out) {
  Appendf(out, "<g font-size=\"12\" font-family=\"sans-serif\" font-weight=\"bold\">\n");
  for (const auto& [e, p] : d.events) {
    DrawEventMark(e->kind, c.X(p.x), c.Y(p.y), 6, out);
    char text[96];
    std::snprintf(text, sizeof(text), "p%d %s, t = %g s", e->pedestrian,
                  e->kind == PedestrianEvent::Kind::kStop ? "stops" : "turns back", e->time);
    DrawLabel(c, c.X(p.x), c.Y(p.y) + 16, text, kEventColor, "ped-event-label", out);
  }
  // Labels of contacts close together are stacked, not drawn over each other.
  std::vector<std::pair<double, double>> placed;
  for (const Contact* k : d.contacts) {
    const double x = c.X(k->point.x), y = c.Y(k->point.y);
    DrawCross(x, y, 8, out);
    double ly = y - 10;
    for (const auto& [px, py] : placed) {
      if (std::abs(px - x) < 120 && std::abs(py - ly) < 14) ly = py - 15;
    }
    placed.emplace_back(x, ly);
    char text[96];
    std::snprintf(text, sizeof(text), "%s \xc3\x97 %s, t = %.2f s", RobotName(k->robot),
                  OtherName(*k).c_str(), k->time);
    DrawLabel(c, x, ly, text, kCollisionColor, "collision-label", out);
  }
  Appendf(out, "</g>\n");
}

// Each pedestrian's number at its first position, so a label's "p3" can be found.
void DrawPedestrianNumbers(const AgentView& av, const Canvas& c, std::string* out) {
  Appendf(out, "<g font-size=\"10\" font-family=\"sans-serif\" text-anchor=\"end\">\n");
  Vec2 p;
  for (size_t k = av.num_robots(); k < av.count(); ++k) {
    for (size_t f = 0; f < av.rec.frames.size(); ++f) {
      if (!av.Position(f, k, &p)) continue;
      const double off = av.Radius(k) * c.ppm * 0.75 + 2.0;
      Appendf(out, "<text x=\"%.2f\" y=\"%.2f\" fill=\"%s\">p%zu</text>\n", c.X(p.x) - off,
              c.Y(p.y) + off + 8, av.Color(k), k - av.num_robots());
      break;
    }
  }
  Appendf(out, "</g>\n");
}

void DrawHeader(const std::vector<std::string>& title, const std::vector<LegendItem>& legend,
                const std::string& plain_title, std::string* out) {
  out->append("<title>" + EscapeXml(plain_title) + "</title>\n");
  Appendf(out, "<g font-size=\"13\" font-family=\"sans-serif\" font-weight=\"bold\" "
          "fill=\"#222222\">\n");
  for (size_t i = 0; i < title.size(); ++i) {
    Appendf(out, "<text x=\"12\" y=\"%.1f\">", kHeaderPadPx + 13 + i * kTitleLinePx);
    out->append(EscapeXml(title[i]));
    out->append("</text>\n");
  }
  Appendf(out, "</g>\n<g font-size=\"12\" font-family=\"sans-serif\" fill=\"#222222\">\n");
  for (const LegendItem& it : legend) DrawLegendItem(it, out);
  Appendf(out, "</g>\n");
}

}  // namespace

std::string RenderEpisodeSvg(const EpisodeRecord& record, const SvgOptions& options) {
  const AgentView av{record};
  Canvas c = MakeCanvas(av, options);
  const Drawn drawn = WhatIsDrawn(av);
  const std::vector<std::string> title = TitleLines(record, c.width());
  std::string plain_title;
  for (const std::string& line : title) plain_title += (plain_title.empty() ? "" : " \xc2\xb7 ") + line;
  std::vector<LegendItem> legend = LegendItems(av, drawn);
  const double legend_top = kHeaderPadPx + title.size() * kTitleLinePx + kLegendRowPx / 2;
  const int legend_rows = LayOutLegend(legend, c.width(), legend_top);
  c.top = kHeaderPadPx + title.size() * kTitleLinePx + legend_rows * kLegendRowPx + 2;
  std::string out;
  out.reserve(8192 + record.frames.size() * av.count() * 16);
  Appendf(&out, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
          "viewBox=\"0 0 %.2f %.2f\">\n", std::ceil(c.width()), std::ceil(c.height()),
          c.width(), c.height());
  Appendf(&out, "<rect x=\"0\" y=\"0\" width=\"%.2f\" height=\"%.2f\" fill=\"white\"/>\n",
          c.width(), c.height());
  if (options.grid) DrawGrid(c, &out);
  DrawTrajectories(av, c, &out);
  DrawDiscs(av, c, options, &out);
  DrawTimeLabels(av, c, options, &out);
  DrawPedestrianNumbers(av, c, &out);
  if (IsFinite(record.leader_goal)) {
    DrawStarAt(c.X(record.leader_goal.x), c.Y(record.leader_goal.y), 0.3 * c.ppm, &out);
  }
  for (size_t i = 0; i < record.follower_goals.size(); ++i) {
    const Vec2& g = record.follower_goals[i];
    if (IsFinite(g)) DrawFollowerGoal(c.X(g.x), c.Y(g.y), 0.2 * c.ppm, kRobotColors[(i + 1) % 3], &out);
  }
  DrawMarkers(drawn, c, &out);
  DrawHeader(title, legend, plain_title, &out);
  out += "</svg>\n";
  return out;
}

void AppendFrame(const WorldState& state, EpisodeRecord* record) {
  if (record->frames.empty()) {
    record->leader_goal = state.robots[0].goal;
    record->follower_goals.clear();
    for (size_t i = 1; i < state.robots.size(); ++i) record->follower_goals.push_back(state.robots[i].goal);
    record->robot_radius = state.robots[0].radius;
    if (!state.humans.empty()) record->human_radius = state.humans[0].radius;
  }
  EpisodeFrame frame;
  frame.time = state.time;
  frame.robots.reserve(state.robots.size());
  for (const Agent& a : state.robots) frame.robots.push_back(a.position);
  frame.humans.reserve(state.humans.size());
  for (const Agent& a : state.humans) frame.humans.push_back(a.position);
  record->frames.push_back(std::move(frame));
}

namespace {

// Overlap of robot r with an agent at `other` (radius r_other) during the step from the
// previous frame to this one: the closest approach, and where the discs met then.
bool Touched(Vec2 robot_before, Vec2 robot_after, double r_robot, Vec2 other_before,
             Vec2 other_after, double r_other, Vec2* point) {
  const Vec2 p = robot_before - other_before;
  const Vec2 d = (robot_after - robot_before) - (other_after - other_before);
  const double dd = AbsSq(d);
  const double s = dd > 0.0 ? std::clamp(-Dot(p, d) / dd, 0.0, 1.0) : 0.0;
  const Vec2 a = robot_before + (robot_after - robot_before) * s;
  const Vec2 b = other_before + (other_after - other_before) * s;
  const double gap = Norm(a - b);
  if (gap - r_robot - r_other >= 0.0) return false;
  *point = gap > 1e-12 ? a + (b - a) * (r_robot / (r_robot + r_other)) : a;
  return true;
}

}  // namespace

void AppendStep(const WorldState& state, const StepResult& step, EpisodeRecord* record) {
  if (record->frames.empty() || (step.hit_pedestrian == 0 && step.hit_robot == 0)) {
    AppendFrame(state, record);
    return;
  }
  const EpisodeFrame before = record->frames.back();
  AppendFrame(state, record);
  const EpisodeFrame& after = record->frames.back();
  const int robots = static_cast<int>(std::min(before.robots.size(), after.robots.size()));
  const size_t humans = std::min(before.humans.size(), after.humans.size());
  Vec2 point;
  for (int i = 0; i < robots; ++i) {
    if (step.hit_pedestrian & (1u << i)) {
      for (size_t j = 0; j < humans; ++j) {
        if (Touched(before.robots[i], after.robots[i], record->robot_radius, before.humans[j],
                    after.humans[j], record->human_radius, &point)) {
          record->contacts.push_back({after.time, i, static_cast<int>(j), false, point});
        }
      }
    }
    if (step.hit_robot & (1u << i)) {
      for (int k = i + 1; k < robots; ++k) {  // each pair once, by its lower index
        if (Touched(before.robots[i], after.robots[i], record->robot_radius, before.robots[k],
                    after.robots[k], record->robot_radius, &point)) {
          record->contacts.push_back({after.time, i, k, true, point});
        }
      }
    }
  }
}

void AddScriptedEvents(const WorldModel& model, EpisodeRecord* record) {
  if (model.stop_ped >= 0) {
    record->events.push_back({PedestrianEvent::Kind::kStop, model.stop_ped, model.stop_at});
  }
  if (model.reverse_ped >= 0) {
    record->events.push_back({PedestrianEvent::Kind::kReversal, model.reverse_ped, model.reverse_at});
  }
}

}  // namespace cemrrl::sim
