#pragma once
/// @file
/// A small SVG plotting helper for the self-contained HTML report: axes with "nice" ticks, labels,
/// a legend, polylines (broken at NaN, min/max-decimated to the plot's pixel width), reference
/// lines and bands, circles, markers and text in data coordinates; optional equal aspect for
/// top-down maps. Output is a standalone <svg> element (no scripts, no external resources), and
/// is deterministic for the same input.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace encircle::metrics::svg {

/// Stroke style.
struct Style {
  std::string color = "#1f77b4";
  double width_px = 1.5;
  bool dashed = false;
  double opacity = 1.0;
};

/// A line series y(x).
struct Series {
  std::string label;  ///< legend text; empty: not in the legend
  std::vector<double> x;
  std::vector<double> y;  ///< same length as x; NaN breaks the line
  Style style;
  bool step = false;  ///< draw as a step function (value held until the next sample)
};

/// A plot in data coordinates, rendered to an <svg> element.
class Plot {
 public:
  Plot(std::string title, std::string x_label, std::string y_label);

  Plot& id(std::string id);  ///< element id prefix (unique in a page); default from the title
  Plot& size(int width_px, int height_px);
  Plot& equal_aspect(bool on = true);   ///< one data unit is as long on both axes
  Plot& x_range(double lo, double hi);  ///< fixes the x range (else from the data)
  Plot& y_range(double lo, double hi);  ///< fixes the y range (else from the data)
  Plot& y_tick_step(double step);       ///< y ticks every `step` (else about one per 28 px)
  Plot& add(Series series);
  /// Horizontal reference line; legend entry when label is non-empty.
  Plot& hline(double y, std::string label, Style style);
  /// Vertical reference line with its label written at the top.
  Plot& vline(double x, std::string label, Style style);
  /// Shaded horizontal band lo <= y <= hi.
  Plot& band(double y_lo, double y_hi, std::string label, std::string color, double opacity);
  Plot& circle(double cx, double cy, double r, Style style, std::string label = "");
  /// Axis-aligned rectangle outline (room walls).
  Plot& rect(double x0, double y0, double x1, double y1, Style style, std::string label = "");
  /// A dot of radius_px; with a direction, also a tick of length_px pointing that way (rad, CCW
  /// from +x in data coordinates; meaningful with equal_aspect).
  Plot& marker(double x, double y, double radius_px, std::string color,
               std::optional<double> direction_rad = std::nullopt, double length_px = 12.0);
  /// Text starting 5 px right of (x, y), its baseline dy_px below it (negative: above).
  Plot& text(double x, double y, std::string text, std::string color = "#333", double dy_px = -5.0);

  /// The <svg> element. Throws InvalidArgument when a series' x and y differ in length.
  std::string render() const;

 private:
  struct Line {
    double value;
    std::string label;
    Style style;
  };
  struct Band {
    double lo, hi;
    std::string label, color;
    double opacity;
  };
  struct Circle {
    double cx, cy, r;
    Style style;
    std::string label;
  };
  struct Rect {
    double x0, y0, x1, y1;
    Style style;
    std::string label;
  };
  struct Marker {
    double x, y, radius_px;
    std::string color;
    std::optional<double> direction_rad;
    double length_px;
  };
  struct Text {
    double x, y;
    std::string text, color;
    double dy_px;
  };
  std::string id_, title_, x_label_, y_label_;
  int width_px_ = 640;
  int height_px_ = 300;
  bool equal_aspect_ = false;
  std::optional<std::pair<double, double>> x_range_, y_range_;
  std::optional<double> y_tick_step_;
  std::vector<Series> series_;
  std::vector<Line> hlines_, vlines_;
  std::vector<Band> bands_;
  std::vector<Circle> circles_;
  std::vector<Rect> rects_;
  std::vector<Marker> markers_;
  std::vector<Text> texts_;
};

/// About `max_ticks` or fewer round tick values (1, 2, 5 × 10^k steps) covering [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int max_ticks);
/// Indices of the samples to draw: per finite run (NaN splits runs), per bucket of x (`buckets`
/// equal slices of the run's x span) the first, min-y, max-y and last sample, in index order.
/// Runs with <= 4·buckets samples are kept whole.
std::vector<std::size_t> decimate_indices(const std::vector<double>& x,
                                          const std::vector<double>& y, std::size_t buckets);
/// Escapes & < > " ' for XML text and attributes.
std::string escape(std::string_view text);

}  // namespace encircle::metrics::svg
