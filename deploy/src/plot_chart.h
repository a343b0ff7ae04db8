// A small SVG line-chart writer for `cemrrl plot`: a grid of panels sharing one x axis
// label, each with lines, optional shaded bands (a spread across seeds) and horizontal
// reference lines, and one legend built from what the panels draw, so it cannot list a
// series that is not drawn or miss one that is.
#pragma once

#include <string>
#include <vector>

namespace cemrrl::deploy::plot {

struct Line {
  std::string label;  // legend text; lines with the same label share one legend entry
  std::string color;  // "#1f77b4"
  std::vector<double> x, y;
  std::vector<double> band_lo, band_hi;  // empty, or as long as x: the shaded spread
  bool markers = false;                  // a dot at each point (sparse data)
};

struct RefLine {
  std::string label;
  std::string color;
  double y = 0;
};

struct Panel {
  std::string title;
  std::string y_label;
  bool percent = false;  // y in [0, 100] with ticks 0, 20, ..., 100 and "%"
  std::vector<Line> lines;
  std::vector<RefLine> refs;
};

struct Figure {
  std::string title;
  std::string subtitle;  // one line after the title, e.g. how the curves are smoothed
  std::string x_label;
  std::string band_note;  // what the bands are, in the legend ("band: min–max over seeds")
  std::vector<Panel> panels;
  int columns = 2;
};

// Evenly spaced "nice" tick values (steps 1, 2, 2.5 or 5 × 10^k) covering [lo, hi] with
// about `target` ticks; the first and last tick enclose the range.
struct Ticks {
  std::vector<double> values;
  double step = 1;
};
Ticks NiceTicks(double lo, double hi, int target = 6);

// "0", "2.5k", "10k", "1.2M", "0.05", "-3": short and exact at `step`'s precision.
std::string TickLabel(double value, double step);

std::string RenderSvg(const Figure& figure);

}  // namespace cemrrl::deploy::plot
