#include "supervins/eval/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <tuple>

#include <fmt/format.h>

namespace supervins::eval {

namespace {

constexpr int kMarginLeft = 70;
constexpr int kMarginRight = 20;
constexpr int kMarginTop = 40;
constexpr int kMarginBottom = 50;
// Long series are thinned to this many points: the plot cannot show more, the file stays small.
constexpr std::size_t kMaxPointsPerLine = 4000;

// Round tick spacing (1, 2 or 5 times a power of ten) for about `target` ticks.
double tickStep(double span, int target) {
  if (!(span > 0.0)) return 1.0;
  const double raw = span / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * power) return m * power;
  return 10.0 * power;
}

std::string formatTick(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(value) < step * 1e-6) value = 0.0;
  return fmt::format("{:.{}f}", value, decimals);
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void include(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
  void pad() {
    if (!valid()) {
      lo = 0.0;
      hi = 1.0;
    }
    if (hi - lo < 1e-12) {
      const double half = std::max(std::abs(lo) * 0.05, 0.5);
      lo -= half;
      hi += half;
    }
  }
};

}  // namespace

std::string escapeXml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

SvgPlot::SvgPlot(std::string title, std::string x_label, std::string y_label, int width, int height)
    : title_(std::move(title)),
      x_label_(std::move(x_label)),
      y_label_(std::move(y_label)),
      width_(width),
      height_(height) {}

void SvgPlot::addLine(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
                      const std::string& label, double stroke_width, const std::string& dash) {
  Series s{Series::Kind::kLine, {}, {}, stroke_width, color, label, dash};
  const std::size_t n = std::min(x.size(), y.size());
  const std::size_t stride = std::max<std::size_t>(1, (n + kMaxPointsPerLine - 1) / kMaxPointsPerLine);
  for (std::size_t i = 0; i < n; i += stride) {
    s.x.push_back(x[i]);
    s.y.push_back(y[i]);
  }
  if (n > 0 && (n - 1) % stride != 0) {
    s.x.push_back(x[n - 1]);
    s.y.push_back(y[n - 1]);
  }
  series_.push_back(std::move(s));
}

void SvgPlot::addBars(const std::vector<double>& x, const std::vector<double>& height, double bar_width,
                      const std::string& color, const std::string& label) {
  series_.push_back({Series::Kind::kBars, x, height, bar_width, color, label, ""});
}

void SvgPlot::addHorizontalLine(double y, const std::string& color, const std::string& label) {
  series_.push_back({Series::Kind::kHorizontal, {}, {y}, 1.0, color, label, "6,4"});
}

void SvgPlot::addMarker(double x, double y, const std::string& color, const std::string& label) {
  series_.push_back({Series::Kind::kMarker, {x}, {y}, 4.0, color, label, ""});
}

void SvgPlot::addMarkers(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
                         const std::string& label, double radius) {
  const std::size_t n = std::min(x.size(), y.size());
  series_.push_back({Series::Kind::kMarker,
                     {x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n)},
                     {y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n)},
                     radius,
                     color,
                     label,
                     ""});
}

void SvgPlot::addVerticalLine(double x, const std::string& color, const std::string& label, const std::string& dash) {
  series_.push_back({Series::Kind::kVertical, {x}, {}, 1.2, color, label, dash});
}

void SvgPlot::addBand(double x0, double x1, const std::string& color, const std::string& label, double opacity) {
  series_.push_back({Series::Kind::kBand, {std::min(x0, x1), std::max(x0, x1)}, {}, 0.0, color, label, "", opacity});
}

void SvgPlot::addBox(double x, const BoxValues& box, double box_width, const std::string& color,
                     const std::string& label) {
  series_.push_back({Series::Kind::kBox,
                     {x},
                     {box.whisker_low, box.q1, box.median, box.q3, box.whisker_high},
                     box_width,
                     color,
                     label,
                     ""});
}

std::string SvgPlot::render() const {
  Range xr;
  Range yr;
  for (const auto& s : series_) {
    switch (s.kind) {
      case Series::Kind::kLine:
      case Series::Kind::kMarker:
        for (const double v : s.x) xr.include(v);
        for (const double v : s.y) yr.include(v);
        break;
      case Series::Kind::kBars:
        for (const double v : s.x) {
          xr.include(v - s.width / 2);
          xr.include(v + s.width / 2);
        }
        yr.include(0.0);
        for (const double v : s.y) yr.include(v);
        break;
      case Series::Kind::kHorizontal:
        yr.include(s.y.front());
        break;
      case Series::Kind::kVertical:
        xr.include(s.x.front());
        break;
      case Series::Kind::kBand:
        for (const double v : s.x) xr.include(v);
        break;
      case Series::Kind::kBox:
        xr.include(s.x.front() - s.width / 2);
        xr.include(s.x.front() + s.width / 2);
        for (const double v : s.y) yr.include(v);
        break;
    }
  }
  if (x_range_) std::tie(xr.lo, xr.hi) = *x_range_;
  if (y_range_) std::tie(yr.lo, yr.hi) = *y_range_;
  xr.pad();
  yr.pad();
  const double plot_w = width_ - kMarginLeft - kMarginRight;
  const double plot_h = height_ - kMarginTop - kMarginBottom;
  // A little head room so lines do not touch the frame.
  const double x_pad = x_range_ ? 0.0 : 0.03 * (xr.hi - xr.lo);
  const double y_pad = y_range_ ? 0.0 : 0.05 * (yr.hi - yr.lo);
  xr.lo -= x_pad;
  xr.hi += x_pad;
  yr.lo -= y_pad;
  yr.hi += y_pad;
  if (equal_aspect_) {
    const double units_per_px = std::max((xr.hi - xr.lo) / plot_w, (yr.hi - yr.lo) / plot_h);
    const double cx = 0.5 * (xr.lo + xr.hi);
    const double cy = 0.5 * (yr.lo + yr.hi);
    xr.lo = cx - 0.5 * units_per_px * plot_w;
    xr.hi = cx + 0.5 * units_per_px * plot_w;
    yr.lo = cy - 0.5 * units_per_px * plot_h;
    yr.hi = cy + 0.5 * units_per_px * plot_h;
  }
  const auto px = [&](double x) { return kMarginLeft + (x - xr.lo) / (xr.hi - xr.lo) * plot_w; };
  const auto py = [&](double y) { return kMarginTop + (yr.hi - y) / (yr.hi - yr.lo) * plot_h; };

  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\"{} width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
      "font-family=\"sans-serif\" font-size=\"12\">\n",
      id_.empty() ? "" : fmt::format(" id=\"{}\"", escapeXml(id_)), width_, height_, width_, height_);
  svg += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>\n", width_, height_);
  svg += fmt::format("<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\" font-weight=\"bold\">{}</text>\n",
                     width_ / 2, escapeXml(title_));
  svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#333\"/>\n",
                     kMarginLeft, kMarginTop, plot_w, plot_h);

  const auto roundTicks = [](const Range& r, int target) {
    std::vector<Tick> ticks;
    const double step = tickStep(r.hi - r.lo, target);
    for (double v = std::ceil(r.lo / step) * step; v <= r.hi + 1e-9 * step; v += step)
      ticks.emplace_back(v, formatTick(v, step));
    return ticks;
  };
  for (const auto& [v, label] : x_ticks_ ? *x_ticks_ : roundTicks(xr, 8)) {
    if (v < xr.lo || v > xr.hi) continue;
    const double x = px(v);
    svg += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#e4e4e4\"/>\n", x,
                       kMarginTop, kMarginTop + plot_h);
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", x,
                       kMarginTop + plot_h + 16, escapeXml(label));
  }
  for (const auto& [v, label] : y_ticks_ ? *y_ticks_ : roundTicks(yr, 6)) {
    if (v < yr.lo || v > yr.hi) continue;
    const double y = py(v);
    svg += fmt::format("<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"#e4e4e4\"/>\n",
                       kMarginLeft, y, kMarginLeft + plot_w);
    svg += fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", kMarginLeft - 6, y + 4,
                       escapeXml(label));
  }
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", kMarginLeft + plot_w / 2,
                     height_ - 12, escapeXml(x_label_));
  svg += fmt::format(
      "<text x=\"16\" y=\"{0:.1f}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {0:.1f})\">{1}</text>\n",
      kMarginTop + plot_h / 2, escapeXml(y_label_));

  // Clip-path ids are page-wide: each plot needs its own, or all plots clip to the first one's.
  const std::string clip_id =
      id_.empty() ? fmt::format("plot-area-{:x}", std::hash<std::string>{}(title_ + x_label_ + y_label_) ^
                                                      static_cast<std::size_t>(width_ * 7919 + height_))
                  : escapeXml(id_) + "-area";
  svg += fmt::format(
      "<clipPath id=\"{0}\"><rect x=\"{1}\" y=\"{2}\" width=\"{3:.1f}\" height=\"{4:.1f}\"/></clipPath>\n<g "
      "clip-path=\"url(#{0})\">\n",
      clip_id, kMarginLeft, kMarginTop, plot_w, plot_h);
  // Bands first: they are the background of the other series.
  for (const auto& s : series_) {
    if (s.kind != Series::Kind::kBand) continue;
    const double x0 = std::max(px(s.x[0]), static_cast<double>(kMarginLeft));
    const double x1 = std::min(px(s.x[1]), kMarginLeft + plot_w);
    if (x1 <= x0) continue;
    svg += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\" fill-opacity=\"{}\"/>\n", x0,
        kMarginTop, std::max(0.5, x1 - x0), plot_h, s.color, s.opacity);
  }
  for (const auto& s : series_) {
    switch (s.kind) {
      case Series::Kind::kLine: {
        std::string points;
        for (std::size_t i = 0; i < s.x.size(); ++i) points += fmt::format("{:.1f},{:.1f} ", px(s.x[i]), py(s.y[i]));
        svg += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"{} points=\"{}\"/>\n", s.color,
                           s.width, s.dash.empty() ? "" : fmt::format(" stroke-dasharray=\"{}\"", s.dash), points);
        break;
      }
      case Series::Kind::kBars:
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          const double x0 = px(s.x[i] - s.width / 2);
          const double x1 = px(s.x[i] + s.width / 2);
          const double y0 = py(std::max(0.0, s.y[i]));
          svg += fmt::format(
              "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\" fill-opacity=\"0.6\" "
              "stroke=\"{}\" stroke-width=\"0.5\"/>\n",
              x0, y0, std::max(0.5, x1 - x0), std::max(0.0, py(0.0) - y0), s.color, s.color);
        }
        break;
      case Series::Kind::kHorizontal:
        svg += fmt::format(
            "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" stroke-width=\"1.2\" "
            "stroke-dasharray=\"{4}\"/>\n",
            kMarginLeft, py(s.y.front()), kMarginLeft + plot_w, s.color, s.dash);
        break;
      case Series::Kind::kMarker:
        for (std::size_t i = 0; i < s.x.size(); ++i)
          svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{}\" fill=\"{}\"/>\n", px(s.x[i]), py(s.y[i]),
                             s.width, s.color);
        break;
      case Series::Kind::kVertical:
        svg += fmt::format(
            "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"{3}\" stroke-width=\"{4}\"{5}/>\n",
            px(s.x.front()), kMarginTop, kMarginTop + plot_h, s.color, s.width,
            s.dash.empty() ? "" : fmt::format(" stroke-dasharray=\"{}\"", s.dash));
        break;
      case Series::Kind::kBand:
        break;  // drawn first
      case Series::Kind::kBox: {
        const double x0 = px(s.x.front() - s.width / 2);
        const double x1 = px(s.x.front() + s.width / 2);
        const double xm = px(s.x.front());
        const double whisker_low = py(s.y[0]);
        const double q1 = py(s.y[1]);
        const double median = py(s.y[2]);
        const double q3 = py(s.y[3]);
        const double whisker_high = py(s.y[4]);
        svg += fmt::format(
            "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"{3}\"/>\n"
            "<line x1=\"{0:.1f}\" y1=\"{4:.1f}\" x2=\"{0:.1f}\" y2=\"{5:.1f}\" stroke=\"{3}\"/>\n",
            xm, whisker_low, q1, s.color, q3, whisker_high);
        for (const double y : {whisker_low, whisker_high})
          svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\"/>\n",
                             xm - (x1 - x0) / 4, y, xm + (x1 - x0) / 4, y, s.color);
        svg += fmt::format(
            "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\" fill-opacity=\"0.35\" "
            "stroke=\"{}\"/>\n",
            x0, q3, std::max(1.0, x1 - x0), std::max(1.0, q1 - q3), s.color, s.color);
        svg += fmt::format(
            "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" "
            "stroke-width=\"2\"/>\n",
            x0, median, x1, median, s.color);
        break;
      }
    }
  }
  svg += "</g>\n";

  // Legend, top right inside the plot, on a white box sized to the longest label; a label
  // repeated with the same colour (the bands of one state, the boxes of one estimate) once.
  std::vector<const Series*> legend;
  for (const auto& s : series_) {
    if (s.label.empty()) continue;
    const bool seen = std::any_of(legend.begin(), legend.end(),
                                  [&](const Series* l) { return l->label == s.label && l->color == s.color; });
    if (!seen) legend.push_back(&s);
  }
  const std::size_t labelled = legend.size();
  std::size_t longest = 0;
  for (const Series* s : legend) longest = std::max(longest, s->label.size());
  const double box_w = 34.0 + 6.8 * static_cast<double>(longest);
  const double lx = kMarginLeft + plot_w - box_w - 6;
  if (labelled > 0)
    svg += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{}\" width=\"{:.1f}\" height=\"{}\" fill=\"white\" fill-opacity=\"0.85\" "
        "stroke=\"#ccc\"/>\n",
        lx - 4, kMarginTop + 4, box_w, 16 * labelled + 6);
  double ly = kMarginTop + 18;
  for (const Series* legend_series : legend) {
    const Series& s = *legend_series;
    if (s.kind == Series::Kind::kBars || s.kind == Series::Kind::kBand || s.kind == Series::Kind::kBox) {
      svg +=
          fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"18\" height=\"8\" fill=\"{}\" fill-opacity=\"0.6\"/>\n",
                      lx, ly - 8, s.color);
    } else if (s.kind == Series::Kind::kMarker) {
      svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"4\" fill=\"{}\"/>\n", lx + 9, ly - 4, s.color);
    } else {
      svg += fmt::format(
          "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" "
          "stroke-width=\"2\"{4}/>\n",
          lx, ly - 4, lx + 18, s.color, s.dash.empty() ? "" : fmt::format(" stroke-dasharray=\"{}\"", s.dash));
    }
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n", lx + 24, ly, escapeXml(s.label));
    ly += 16;
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace supervins::eval
