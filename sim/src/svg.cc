// Episode → SVG (see svg.h). Outline: bounds → canvas transform → grid → trajectories →
// agent discs at a few times (fading in) → time numbers → goal star → legend → caption.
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
constexpr double kLegendPx = 30.0;   // legend row above the plot
constexpr double kCaptionPx = 28.0;  // caption row below it

// printf-style append (SVG is plain text; this keeps number formatting in one place).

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
};

// World metres → SVG pixels (y up in the world, down in SVG).
struct Canvas {
  double min_x = 0, max_x = 0, min_y = 0, max_y = 0, ppm = 60;
  double X(double x) const { return (x - min_x) * ppm; }
  double Y(double y) const { return kLegendPx + (max_y - y) * ppm; }
  double width() const { return (max_x - min_x) * ppm; }
  double height() const { return kLegendPx + (max_y - min_y) * ppm + kCaptionPx; }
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

// Small numbers (seconds) next to each agent every label_every seconds, t > 0.
void DrawTimeLabels(const AgentView& av, const Canvas& c, const SvgOptions& opt,
                    std::string* out) {
  if (opt.label_every <= 0.0) return;
  Appendf(out, "<g font-size=\"10\" font-family=\"sans-serif\">\n");
  Vec2 p;
  for (size_t k = 0; k < av.count(); ++k) {
    double next = opt.label_every;
    for (size_t f = 0; f < av.rec.frames.size(); ++f) {
      const double t = av.rec.frames[f].time;
      if (t + 1e-9 < next) continue;
      while (next <= t + 1e-9) next += opt.label_every;
      if (!av.Position(f, k, &p)) continue;
      const double off = av.Radius(k) * c.ppm * 0.75 + 2.0;
      Appendf(out, "<text x=\"%.2f\" y=\"%.2f\" fill=\"%s\">%g</text>\n", c.X(p.x) + off,
              c.Y(p.y) - off, av.Color(k), next - opt.label_every);
    }
  }
  Appendf(out, "</g>\n");
}

// A five-pointed star of outer radius `r` px centred at (cx, cy).
void DrawStar(double cx, double cy, double r, std::string* out) {
  Appendf(out, "<polygon class=\"goal\" fill=\"%s\" stroke=\"#7a1010\" stroke-width=\"0.8\" "
          "points=\"", kGoalColor);
  for (int i = 0; i < 10; ++i) {
    const double a = std::numbers::pi / 2 + i * std::numbers::pi / 5;
    const double rr = i % 2 == 0 ? r : r * 0.42;
    Appendf(out, "%.2f,%.2f ", cx + rr * std::cos(a), cy - rr * std::sin(a));
  }
  Appendf(out, "\"/>\n");
}

void DrawLegend(std::string* out) {
  struct Item { const char* label; const char* fill; const char* stroke; };
  const Item items[] = {{"leader", kRobotColors[0], "#333333"},
                        {"follower 1", kRobotColors[1], "#333333"},
                        {"follower 2", kRobotColors[2], "#333333"},
                        {"pedestrians", "white", kHumanColors[1]}};
  Appendf(out, "<g font-size=\"12\" font-family=\"sans-serif\" fill=\"#222222\">\n");
  double x = 12.0;
  for (const Item& it : items) {
    Appendf(out, "<circle cx=\"%.1f\" cy=\"15\" r=\"6\" fill=\"%s\" stroke=\"%s\" "
            "stroke-width=\"1.2\"/>\n<text x=\"%.1f\" y=\"19\">%s</text>\n", x, it.fill,
            it.stroke, x + 10, it.label);
    x += 22.0 + 7.0 * static_cast<double>(std::char_traits<char>::length(it.label));
  }
  DrawStar(x, 15, 8, out);
  Appendf(out, "<text x=\"%.1f\" y=\"19\">leader goal</text>\n</g>\n", x + 12);
}

void DrawCaption(const EpisodeRecord& rec, const Canvas& c, std::string* out) {
  const double t = rec.frames.empty() ? 0.0 : rec.frames.back().time;
  Appendf(out, "<text x=\"%.2f\" y=\"%.2f\" font-size=\"13\" font-family=\"sans-serif\" "
          "text-anchor=\"middle\" fill=\"#222222\">", c.width() / 2, c.height() - 9);
  out->append(EscapeXml(rec.title));
  Appendf(out, "%st = %.2f s</text>\n", rec.title.empty() ? "" : " \xc2\xb7 ", t);
}

}  // namespace

std::string RenderEpisodeSvg(const EpisodeRecord& record, const SvgOptions& options) {
  const AgentView av{record};
  const Canvas c = MakeCanvas(av, options);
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
  if (IsFinite(record.leader_goal)) {
    DrawStar(c.X(record.leader_goal.x), c.Y(record.leader_goal.y), 0.3 * c.ppm, &out);
  }
  DrawLegend(&out);
  DrawCaption(record, c, &out);
  out += "</svg>\n";
  return out;
}

void AppendFrame(const WorldState& state, EpisodeRecord* record) {
  if (record->frames.empty()) {
    record->leader_goal = state.robots[0].goal;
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

}  // namespace cemrrl::sim
