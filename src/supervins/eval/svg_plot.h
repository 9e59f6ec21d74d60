#pragma once
// A small SVG chart writer for the evaluation report: axes with round tick values, line and
// bar series, reference lines and a legend. Enough for the figures the SuperVINS paper shows
// (trajectory top view, error over time, error histogram with a fitted Gaussian), with no
// dependency on a plotting stack.

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace supervins::eval {

/// The five numbers a box of a boxplot draws (boxValues in sub_trajectory_errors.h computes them).
struct BoxValues {
  double whisker_low = 0.0;
  double q1 = 0.0;
  double median = 0.0;
  double q3 = 0.0;
  double whisker_high = 0.0;
};

class SvgPlot {
 public:
  /// A tick at `value` labelled `label`.
  using Tick = std::pair<double, std::string>;

  SvgPlot(std::string title, std::string x_label, std::string y_label, int width = 640, int height = 420);

  /// One data unit is as long on both axes (for trajectory views).
  void setEqualAspect(bool equal) { equal_aspect_ = equal; }
  /// The id of the <svg> element (pages and their tests find plots by it); also keeps the
  /// plot's clip path apart from the other plots' on the same page.
  void setId(std::string id) { id_ = std::move(id); }
  /// Ticks at these values instead of round numbers; an empty list draws none.
  void setXTicks(std::vector<Tick> ticks) { x_ticks_ = std::move(ticks); }
  void setYTicks(std::vector<Tick> ticks) { y_ticks_ = std::move(ticks); }
  /// Fixed axis ranges instead of the data's (the other axis still follows the data).
  void setXRange(double lo, double hi) { x_range_ = {lo, hi}; }
  void setYRange(double lo, double hi) { y_range_ = {lo, hi}; }
  void addLine(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
               const std::string& label, double stroke_width = 1.5, const std::string& dash = "");
  /// Bars centred at x with the given width in data units.
  void addBars(const std::vector<double>& x, const std::vector<double>& height, double bar_width,
               const std::string& color, const std::string& label);
  void addHorizontalLine(double y, const std::string& color, const std::string& label);
  /// A marker (circle) at one point, e.g. the start of a trajectory.
  void addMarker(double x, double y, const std::string& color, const std::string& label);
  /// Markers of one series (e.g. loop closures on a trajectory), radius in pixels.
  void addMarkers(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
                  const std::string& label, double radius = 4.0);
  /// A vertical line across the plot at x (an event on a time axis).
  void addVerticalLine(double x, const std::string& color, const std::string& label, const std::string& dash = "");
  /// A shaded band across the plot's height from x0 to x1 (a state over a time span).
  void addBand(double x0, double x1, const std::string& color, const std::string& label, double opacity = 0.35);
  /// One box of a boxplot centred at x, `box_width` in data units.
  void addBox(double x, const BoxValues& box, double box_width, const std::string& color, const std::string& label);

  std::string render() const;

 private:
  struct Series {
    enum class Kind { kLine, kBars, kHorizontal, kMarker, kVertical, kBand, kBox } kind;
    std::vector<double> x;
    std::vector<double> y;
    double width = 1.5;
    std::string color;
    std::string label;
    std::string dash;
    double opacity = 1.0;
  };

  std::string title_;
  std::string x_label_;
  std::string y_label_;
  int width_;
  int height_;
  bool equal_aspect_ = false;
  std::string id_;
  std::optional<std::vector<Tick>> x_ticks_;
  std::optional<std::vector<Tick>> y_ticks_;
  std::optional<std::pair<double, double>> x_range_;
  std::optional<std::pair<double, double>> y_range_;
  std::vector<Series> series_;
};

/// Escapes text for XML/HTML.
std::string escapeXml(const std::string& text);

}  // namespace supervins::eval
