#pragma once
// A small SVG chart writer for the evaluation report: axes with round tick values, line and
// bar series, reference lines and a legend. Enough for the figures the SuperVINS paper shows
// (trajectory top view, error over time, error histogram with a fitted Gaussian), with no
// dependency on a plotting stack.

#include <string>
#include <vector>

namespace supervins::eval {

class SvgPlot {
 public:
  SvgPlot(std::string title, std::string x_label, std::string y_label, int width = 640, int height = 420);

  /// One data unit is as long on both axes (for trajectory views).
  void setEqualAspect(bool equal) { equal_aspect_ = equal; }
  void addLine(const std::vector<double>& x, const std::vector<double>& y, const std::string& color,
               const std::string& label, double stroke_width = 1.5, const std::string& dash = "");
  /// Bars centred at x with the given width in data units.
  void addBars(const std::vector<double>& x, const std::vector<double>& height, double bar_width,
               const std::string& color, const std::string& label);
  void addHorizontalLine(double y, const std::string& color, const std::string& label);
  /// A marker (circle) at one point, e.g. the start of a trajectory.
  void addMarker(double x, double y, const std::string& color, const std::string& label);

  std::string render() const;

 private:
  struct Series {
    enum class Kind { kLine, kBars, kHorizontal, kMarker } kind;
    std::vector<double> x;
    std::vector<double> y;
    double width = 1.5;
    std::string color;
    std::string label;
    std::string dash;
  };

  std::string title_;
  std::string x_label_;
  std::string y_label_;
  int width_;
  int height_;
  bool equal_aspect_ = false;
  std::vector<Series> series_;
};

/// Escapes text for XML/HTML.
std::string escapeXml(const std::string& text);

}  // namespace supervins::eval
