#include "plot_chart.h"
#include "cemrrl/base/svg_text.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>

namespace cemrrl::deploy::plot {
namespace {

constexpr double kPanelW = 470, kPanelH = 250;           // one panel, axes included
constexpr double kLeft = 62, kRight = 14, kTop = 26, kBottom = 40;  // plot-area margins
constexpr double kLegendRowH = 20, kTitleH = 34, kMarginX = 10;


struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

// Maps data to pixels inside one panel's plot area.
struct Frame {
  double x0, y0, w, h;  // plot area in pixels
  double xlo, xhi, ylo, yhi;
  double X(double x) const { return x0 + w * (x - xlo) / (xhi - xlo); }
  double Y(double y) const { return y0 + h * (1 - (y - ylo) / (yhi - ylo)); }
};

std::string Points(const Frame& f, const std::vector<double>& x, const std::vector<double>& y) {
  std::string out;
  for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (!std::isfinite(y[i])) continue;
    Appendf(&out, "%s%.1f,%.1f", out.empty() ? "" : " ", f.X(x[i]), f.Y(y[i]));
  }
  return out;
}

struct LegendItem {
  std::string label, color;
  enum Kind { kLine, kLineBand, kRef } kind;
};

// Unique labels in drawing order, each with the way it is drawn.
std::vector<LegendItem> CollectLegend(const Figure& fig) {
  std::vector<LegendItem> items;
  auto add = [&items](const LegendItem& item) {
    for (LegendItem& i : items) {
      if (i.label != item.label) continue;
      if (item.kind == LegendItem::kLineBand && i.kind == LegendItem::kLine) i.kind = item.kind;
      return;
    }
    items.push_back(item);
  };
  for (const Panel& p : fig.panels) {
    for (const Line& l : p.lines) {
      add({l.label, l.color, l.band_lo.empty() ? LegendItem::kLine : LegendItem::kLineBand});
    }
    for (const RefLine& r : p.refs) add({r.label, r.color, LegendItem::kRef});
  }
  return items;
}

// Legend rows laid out left to right; returns the rows' total height.
double DrawLegend(std::string* svg, const std::vector<LegendItem>& items, const std::string& note,
                  double y, double width) {
  double x = kMarginX + 8, rows = 1;
  auto entry_width = [](const std::string& label) { return 40 + 7.0 * label.size(); };
  for (const LegendItem& it : items) {
    const double w = entry_width(it.label);
    if (x + w > width - kMarginX && x > kMarginX + 8) {
      x = kMarginX + 8;
      y += kLegendRowH;
      ++rows;
    }
    const std::string color = EscapeXml(it.color);
    Appendf(svg, "<g class=\"legend-entry\" data-label=\"%s\">", EscapeXml(it.label).c_str());
    if (it.kind == LegendItem::kLineBand) {
      Appendf(svg, "<rect x=\"%.1f\" y=\"%.1f\" width=\"26\" height=\"10\" fill=\"%s\" "
                   "fill-opacity=\"0.2\"/>", x, y - 9, color.c_str());
    }
    Appendf(svg, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                 "stroke-width=\"2\"%s/>",
            x, y - 4, x + 26, y - 4, color.c_str(),
            it.kind == LegendItem::kRef ? " stroke-dasharray=\"6,4\"" : "");
    Appendf(svg, "<text class=\"legend\" x=\"%.1f\" y=\"%.1f\">%s</text></g>\n", x + 32, y,
            EscapeXml(it.label).c_str());
    x += w;
  }
  if (!note.empty()) {
    const double w = 7.0 * note.size();
    if (x + w > width - kMarginX && x > kMarginX + 8) {
      x = kMarginX + 8;
      y += kLegendRowH;
      ++rows;
    }
    Appendf(svg, "<text class=\"legend-note\" x=\"%.1f\" y=\"%.1f\" fill=\"#555\">%s</text>\n",
            x, y, EscapeXml(note).c_str());
  }
  return rows * kLegendRowH;
}

void DrawPanel(std::string* svg, const Panel& p, int index, const std::string& x_label,
               double px, double py, double xlo, double xhi) {
  Range yr;
  for (const Line& l : p.lines) {
    for (double v : l.y) yr.Add(v);
    for (double v : l.band_lo) yr.Add(v);
    for (double v : l.band_hi) yr.Add(v);
  }
  for (const RefLine& r : p.refs) yr.Add(r.y);
  Ticks yt;
  if (p.percent) {
    yt.step = 20;
    for (int v = 0; v <= 100; v += 20) yt.values.push_back(v);
  } else {
    if (yr.empty()) yr = Range{0, 1};
    yt = NiceTicks(yr.lo, yr.hi, 5);
  }
  const Ticks xt = NiceTicks(xlo, xhi, 6);
  const Frame f{px + kLeft, py + kTop, kPanelW - kLeft - kRight, kPanelH - kTop - kBottom,
                xt.values.front(), xt.values.back(), yt.values.front(), yt.values.back()};
  Appendf(svg, "<g class=\"panel\" data-title=\"%s\">\n", EscapeXml(p.title).c_str());
  Appendf(svg, "<text x=\"%.1f\" y=\"%.1f\" font-weight=\"bold\">%s</text>\n", f.x0, py + 16,
          EscapeXml(p.title).c_str());
  for (double v : yt.values) {
    Appendf(svg, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#e4e4e4\"/>"
                 "<text class=\"ytick\" x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%s%s</text>\n",
            f.x0, f.Y(v), f.x0 + f.w, f.Y(v), f.x0 - 5, f.Y(v) + 4,
            TickLabel(v, yt.step).c_str(), p.percent ? "%" : "");
  }
  for (double v : xt.values) {
    Appendf(svg, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#f0f0f0\"/>"
                 "<text class=\"xtick\" x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
            f.X(v), f.y0, f.X(v), f.y0 + f.h, f.X(v), f.y0 + f.h + 15,
            TickLabel(v, xt.step).c_str());
  }
  Appendf(svg, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
               "stroke=\"#888\"/>\n", f.x0, f.y0, f.w, f.h);
  Appendf(svg, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\" fill=\"#444\">%s</text>\n",
          f.x0 + f.w / 2, f.y0 + f.h + 32, EscapeXml(x_label).c_str());
  const double ly = f.y0 + f.h / 2;
  Appendf(svg, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\" fill=\"#444\" "
               "transform=\"rotate(-90 %.1f %.1f)\">%s</text>\n",
          px + 14, ly, px + 14, ly, EscapeXml(p.y_label).c_str());
  // A percent axis is fixed and a band may reach past it: the data are clipped to the area.
  Appendf(svg, "<clipPath id=\"area%d\"><rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" "
               "height=\"%.1f\"/></clipPath>\n<g clip-path=\"url(#area%d)\">\n",
          index, f.x0 - 3, f.y0 - 3, f.w + 6, f.h + 6, index);
  // Bands under every line, so no band hides a line.
  for (const Line& l : p.lines) {
    if (l.band_lo.empty()) continue;
    std::string pts = Points(f, l.x, l.band_hi);
    std::vector<double> rx(l.x.rbegin(), l.x.rend()), rlo(l.band_lo.rbegin(), l.band_lo.rend());
    pts += ' ';
    pts += Points(f, rx, rlo);
    Appendf(svg, "<polygon class=\"band\" data-label=\"%s\" fill=\"%s\" fill-opacity=\"0.2\" "
                 "stroke=\"none\" points=\"",
            EscapeXml(l.label).c_str(), EscapeXml(l.color).c_str());
    *svg += pts + "\"/>\n";
  }
  for (const RefLine& r : p.refs) {
    Appendf(svg, "<line class=\"baseline\" data-label=\"%s\" x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" "
                 "y2=\"%.1f\" stroke=\"%s\" stroke-width=\"1.5\" stroke-dasharray=\"6,4\"/>\n",
            EscapeXml(r.label).c_str(), f.x0, f.Y(r.y), f.x0 + f.w, f.Y(r.y),
            EscapeXml(r.color).c_str());
  }
  for (const Line& l : p.lines) {
    Appendf(svg, "<polyline class=\"series\" data-label=\"%s\" fill=\"none\" stroke=\"%s\" "
                 "stroke-width=\"1.6\" stroke-linejoin=\"round\" points=\"",
            EscapeXml(l.label).c_str(), EscapeXml(l.color).c_str());
    *svg += Points(f, l.x, l.y) + "\"/>\n";
    if (!l.markers) continue;
    for (size_t i = 0; i < l.x.size() && i < l.y.size(); ++i) {
      if (!std::isfinite(l.y[i])) continue;
      Appendf(svg, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"2.5\" fill=\"%s\"/>", f.X(l.x[i]),
              f.Y(l.y[i]), EscapeXml(l.color).c_str());
    }
    *svg += "\n";
  }
  *svg += "</g>\n</g>\n";
}

}  // namespace

Ticks NiceTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (hi < lo) std::swap(lo, hi);
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
    const double pad = std::abs(hi) > 0 ? std::abs(hi) * 0.1 : 1.0;
    lo -= pad;
    hi += pad;
  }
  const double raw = (hi - lo) / std::max(1, target - 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * mag;
  for (double m : {1.0, 2.0, 2.5, 5.0}) {
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  }
  Ticks t;
  t.step = step;
  const double first = std::floor(lo / step + 1e-9) * step;
  for (double v = first; v < hi + step * (1 - 1e-9); v += step) {
    t.values.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  }
  if (t.values.size() < 2) t.values.push_back(first + step);
  return t;
}

std::string TickLabel(double value, double step) {
  if (value == 0) return "0";  // not "0k"
  char buf[32];
  const double a = std::abs(step);
  auto decimals = [](double s) {
    int d = 0;
    while (d < 6 && std::abs(s * std::pow(10.0, d) - std::round(s * std::pow(10.0, d))) > 1e-6) ++d;
    return d;
  };
  if (a >= 1e6 || (std::abs(value) >= 1e6 && a >= 1e5)) {
    std::snprintf(buf, sizeof(buf), "%.*fM", decimals(step / 1e6), value / 1e6);
  } else if (a >= 1000 || (std::abs(value) >= 1000 && a >= 100)) {
    std::snprintf(buf, sizeof(buf), "%.*fk", decimals(step / 1e3), value / 1e3);
  } else {
    std::snprintf(buf, sizeof(buf), "%.*f", decimals(step), value);
  }
  std::string s = buf;
  // "5.0k" -> "5k", "0.50" -> "0.5": a tick reads as short as its value allows.
  const size_t dot = s.find('.');
  if (dot != std::string::npos) {
    const size_t unit = s.find_first_of("kM", dot);
    const std::string suffix = unit == std::string::npos ? "" : s.substr(unit);
    std::string digits = s.substr(0, unit);
    while (digits.back() == '0') digits.pop_back();
    if (digits.back() == '.') digits.pop_back();
    s = digits + suffix;
  }
  if (s == "-0") s = "0";
  return s;
}

std::string RenderSvg(const Figure& fig) {
  const int cols = std::max(1, std::min<int>(fig.columns, static_cast<int>(fig.panels.size())));
  const int rows = (static_cast<int>(fig.panels.size()) + cols - 1) / cols;
  const double width = 2 * kMarginX + cols * kPanelW;
  const std::vector<LegendItem> legend = CollectLegend(fig);
  // The legend's height depends on its wrapping: draw it into a scratch string first.
  std::string legend_svg;
  const double legend_h = DrawLegend(&legend_svg, legend, fig.band_note, kTitleH + 14, width);
  const double top = kTitleH + legend_h + 6;
  const double height = top + rows * kPanelH + 8;
  std::string svg;
  Appendf(&svg, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\" font-size=\"12\">\n",
          width, height, width, height);
  Appendf(&svg, "<rect width=\"%.0f\" height=\"%.0f\" fill=\"white\"/>\n", width, height);
  Appendf(&svg, "<text x=\"%.1f\" y=\"22\" font-size=\"15\" font-weight=\"bold\">%s"
                "<tspan font-size=\"12\" font-weight=\"normal\" fill=\"#555\" dx=\"12\">%s"
                "</tspan></text>\n",
          kMarginX + 8, EscapeXml(fig.title).c_str(), EscapeXml(fig.subtitle).c_str());
  svg += legend_svg;
  Range xr;
  for (const Panel& p : fig.panels) {
    for (const Line& l : p.lines) {
      for (double v : l.x) xr.Add(v);
    }
  }
  if (xr.empty()) xr = Range{0, 1};
  xr.lo = std::min(xr.lo, 0.0);  // episodes count from 0
  for (size_t i = 0; i < fig.panels.size(); ++i) {
    const double px = kMarginX + (i % cols) * kPanelW;
    const double py = top + (i / cols) * kPanelH;
    DrawPanel(&svg, fig.panels[i], static_cast<int>(i), fig.x_label, px, py, xr.lo, xr.hi);
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace cemrrl::deploy::plot
