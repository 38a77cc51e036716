#include "encircle/metrics/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "encircle/core/check.hpp"

namespace encircle::metrics::svg {
namespace {

constexpr double kLeftPx = 62.0;
constexpr double kRightPx = 14.0;
constexpr double kBottomPx = 42.0;
constexpr double kTitleRowPx = 26.0;
constexpr double kLegendRowPx = 17.0;
constexpr double kCharWidthPx = 6.6;     // approximate width of a 12 px sans-serif character
constexpr double kMinPathStepPx = 0.75;  // path decimation: drop points closer than this
constexpr double kNanValue = std::numeric_limits<double>::quiet_NaN();

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string tick_label(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  char buf[32];
  if (std::abs(v) < 0.5 * step) v = 0.0;  // no "-0"
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string stroke(const Style& s) {
  std::string out = "stroke=\"" + escape(s.color) + "\" stroke-width=\"" + num(s.width_px) + "\"";
  if (s.dashed) out += " stroke-dasharray=\"6 4\"";
  if (s.opacity < 1.0) out += " stroke-opacity=\"" + num(s.opacity) + "\"";
  return out;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
  void make_valid() {
    if (empty()) {
      lo = 0.0;
      hi = 1.0;
    } else if (hi - lo < 1e-12) {
      const double pad = std::max(0.5, 0.1 * std::abs(lo));
      lo -= pad;
      hi += pad;
    }
  }
};

bool non_decreasing(const std::vector<double>& x) {
  double last = -std::numeric_limits<double>::infinity();
  for (double v : x) {
    if (std::isnan(v)) continue;
    if (v < last) return false;
    last = v;
  }
  return true;
}

}  // namespace

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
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
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {
/// The 1, 2, 5 × 10^k step giving at most max_ticks ticks over [lo, hi]; NaN when degenerate.
double nice_step(double lo, double hi, int max_ticks) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi <= lo || max_ticks < 2) return kNanValue;
  const double raw = (hi - lo) / (max_ticks - 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * mag >= raw * (1.0 - 1e-12)) return m * mag;
  }
  return 10.0 * mag;
}
}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int max_ticks) {
  std::vector<double> out;
  const double step = nice_step(lo, hi, max_ticks);
  if (std::isnan(step)) return out;
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (double v = first; v <= hi + 1e-9 * step; v += step) {
    out.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return out;
}

std::vector<std::size_t> decimate_indices(const std::vector<double>& x,
                                          const std::vector<double>& y, std::size_t buckets) {
  std::vector<std::size_t> out;
  const std::size_t n = std::min(x.size(), y.size());
  buckets = std::max<std::size_t>(buckets, 1);
  std::size_t i = 0;
  while (i < n) {
    while (i < n && !(std::isfinite(x[i]) && std::isfinite(y[i]))) ++i;
    std::size_t j = i;
    while (j < n && std::isfinite(x[j]) && std::isfinite(y[j])) ++j;
    // Finite run [i, j).
    if (j - i <= 4 * buckets) {
      for (std::size_t k = i; k < j; ++k) out.push_back(k);
    } else {
      const double x0 = x[i], span = x[j - 1] - x[i];
      std::size_t k = i;
      while (k < j) {
        const auto bucket_of = [&](std::size_t idx) {
          if (!(span > 0.0)) return std::size_t{0};
          const double f = (x[idx] - x0) / span * static_cast<double>(buckets);
          return std::min(buckets - 1, static_cast<std::size_t>(std::max(0.0, f)));
        };
        const std::size_t b = bucket_of(k);
        std::size_t first = k, last = k, lo = k, hi = k;
        while (k < j && bucket_of(k) == b) {
          if (y[k] < y[lo]) lo = k;
          if (y[k] > y[hi]) hi = k;
          last = k;
          ++k;
        }
        std::size_t pick[4] = {first, lo, hi, last};
        std::sort(pick, pick + 4);
        for (std::size_t p = 0; p < 4; ++p) {
          if (p == 0 || pick[p] != pick[p - 1]) out.push_back(pick[p]);
        }
      }
    }
    i = j;
  }
  return out;
}

Plot::Plot(std::string title, std::string x_label, std::string y_label)
    : title_(std::move(title)), x_label_(std::move(x_label)), y_label_(std::move(y_label)) {
  for (char c : title_) {
    if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'))
      id_ += c;
    else if (c >= 'A' && c <= 'Z')
      id_ += static_cast<char>(c - 'A' + 'a');
    else if (!id_.empty() && id_.back() != '_')
      id_ += '_';
  }
  if (id_.empty()) id_ = "plot";
}

Plot& Plot::id(std::string id) {
  id_ = std::move(id);
  return *this;
}
Plot& Plot::size(int width_px, int height_px) {
  width_px_ = std::max(width_px, 200);
  height_px_ = std::max(height_px, 120);
  return *this;
}
Plot& Plot::equal_aspect(bool on) {
  equal_aspect_ = on;
  return *this;
}
Plot& Plot::x_range(double lo, double hi) {
  x_range_ = std::make_pair(lo, hi);
  return *this;
}
Plot& Plot::y_range(double lo, double hi) {
  y_range_ = std::make_pair(lo, hi);
  return *this;
}
Plot& Plot::y_tick_step(double step) {
  if (std::isfinite(step) && step > 0.0) y_tick_step_ = step;
  return *this;
}
Plot& Plot::add(Series series) {
  if (series.x.size() != series.y.size()) {
    throw InvalidArgument("svg plot '" + title_ + "': series '" + series.label + "' has " +
                          std::to_string(series.x.size()) + " x and " +
                          std::to_string(series.y.size()) + " y values");
  }
  series_.push_back(std::move(series));
  return *this;
}
Plot& Plot::hline(double y, std::string label, Style style) {
  hlines_.push_back({y, std::move(label), std::move(style)});
  return *this;
}
Plot& Plot::vline(double x, std::string label, Style style) {
  vlines_.push_back({x, std::move(label), std::move(style)});
  return *this;
}
Plot& Plot::band(double y_lo, double y_hi, std::string label, std::string color, double opacity) {
  bands_.push_back({y_lo, y_hi, std::move(label), std::move(color), opacity});
  return *this;
}
Plot& Plot::circle(double cx, double cy, double r, Style style, std::string label) {
  circles_.push_back({cx, cy, r, std::move(style), std::move(label)});
  return *this;
}
Plot& Plot::rect(double x0, double y0, double x1, double y1, Style style, std::string label) {
  rects_.push_back({x0, y0, x1, y1, std::move(style), std::move(label)});
  return *this;
}
Plot& Plot::marker(double x, double y, double radius_px, std::string color,
                   std::optional<double> direction_rad, double length_px) {
  markers_.push_back({x, y, radius_px, std::move(color), direction_rad, length_px});
  return *this;
}
Plot& Plot::text(double x, double y, std::string text, std::string color, double dy_px) {
  texts_.push_back({x, y, std::move(text), std::move(color), dy_px});
  return *this;
}

std::string Plot::render() const {
  // ---- legend layout (rows under the title) ----
  struct Entry {
    std::string label;
    Style style;
    bool swatch;  // filled box (band) instead of a line
  };
  std::vector<Entry> entries;
  for (const auto& s : series_) {
    if (!s.label.empty()) entries.push_back({s.label, s.style, false});
  }
  for (const auto& l : hlines_) {
    if (!l.label.empty()) entries.push_back({l.label, l.style, false});
  }
  for (const auto& b : bands_) {
    if (!b.label.empty()) entries.push_back({b.label, Style{b.color, 1.0, false, b.opacity}, true});
  }
  for (const auto& c : circles_) {
    if (!c.label.empty()) entries.push_back({c.label, c.style, false});
  }
  for (const auto& r : rects_) {
    if (!r.label.empty()) entries.push_back({r.label, r.style, false});
  }
  struct Placed {
    double x, y;
  };
  std::vector<Placed> placed;
  double lx = kLeftPx, row = 0;
  for (const auto& e : entries) {
    const double w = 28.0 + kCharWidthPx * static_cast<double>(e.label.size()) + 14.0;
    if (lx + w > width_px_ - kRightPx && lx > kLeftPx) {
      lx = kLeftPx;
      ++row;
    }
    placed.push_back({lx, kTitleRowPx + 12.0 + row * kLegendRowPx});
    lx += w;
  }
  const double legend_rows = entries.empty() ? 0.0 : row + 1.0;
  const double top = kTitleRowPx + legend_rows * kLegendRowPx + 8.0;
  const double pw = width_px_ - kLeftPx - kRightPx;
  const double ph = height_px_ - top - kBottomPx;

  // ---- data ranges ----
  Range xr, yr;
  for (const auto& s : series_) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
        xr.add(s.x[i]);
        yr.add(s.y[i]);
      }
    }
  }
  for (const auto& l : hlines_) yr.add(l.value);
  for (const auto& l : vlines_) xr.add(l.value);
  for (const auto& c : circles_) {
    xr.add(c.cx - c.r), xr.add(c.cx + c.r), yr.add(c.cy - c.r), yr.add(c.cy + c.r);
  }
  for (const auto& r : rects_) xr.add(r.x0), xr.add(r.x1), yr.add(r.y0), yr.add(r.y1);
  for (const auto& m : markers_) xr.add(m.x), yr.add(m.y);
  for (const auto& t : texts_) xr.add(t.x), yr.add(t.y);
  xr.make_valid();
  yr.make_valid();
  if (equal_aspect_) {
    const double px = 0.04 * (xr.hi - xr.lo), py = 0.04 * (yr.hi - yr.lo);
    xr.lo -= px, xr.hi += px, yr.lo -= py, yr.hi += py;
  } else {
    const double pad = 0.05 * (yr.hi - yr.lo);
    yr.lo -= pad, yr.hi += pad;
  }
  if (x_range_) xr.lo = x_range_->first, xr.hi = x_range_->second;
  if (y_range_) yr.lo = y_range_->first, yr.hi = y_range_->second;
  xr.make_valid();
  yr.make_valid();
  if (equal_aspect_) {
    const double scale = std::min(pw / (xr.hi - xr.lo), ph / (yr.hi - yr.lo));  // px per unit
    const double cx = 0.5 * (xr.lo + xr.hi), cy = 0.5 * (yr.lo + yr.hi);
    xr.lo = cx - 0.5 * pw / scale, xr.hi = cx + 0.5 * pw / scale;
    yr.lo = cy - 0.5 * ph / scale, yr.hi = cy + 0.5 * ph / scale;
  } else if (!y_range_) {
    // Extend the y range to whole tick steps so the frame starts and ends on a labelled tick.
    const double step = nice_step(yr.lo, yr.hi, std::max(3, static_cast<int>(ph / 28.0)));
    if (std::isfinite(step)) {
      yr.lo = std::floor(yr.lo / step + 1e-9) * step;
      yr.hi = std::ceil(yr.hi / step - 1e-9) * step;
    }
  }
  const auto X = [&](double x) { return kLeftPx + (x - xr.lo) / (xr.hi - xr.lo) * pw; };
  const auto Y = [&](double y) { return top + (yr.hi - y) / (yr.hi - yr.lo) * ph; };
  const double px_per_x = pw / (xr.hi - xr.lo), px_per_y = ph / (yr.hi - yr.lo);

  std::string o;
  o.reserve(8192);
  o += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width_px_) +
       "\" height=\"" + std::to_string(height_px_) + "\" viewBox=\"0 0 " +
       std::to_string(width_px_) + " " + std::to_string(height_px_) +
       "\" font-family=\"DejaVu Sans, Liberation Sans, Arial, sans-serif\" font-size=\"12\">\n";
  o += "<defs><clipPath id=\"" + escape(id_) + "_clip\"><rect x=\"" + num(kLeftPx) + "\" y=\"" +
       num(top) + "\" width=\"" + num(pw) + "\" height=\"" + num(ph) + "\"/></clipPath></defs>\n";
  o += "<rect x=\"0\" y=\"0\" width=\"" + std::to_string(width_px_) + "\" height=\"" +
       std::to_string(height_px_) + "\" fill=\"#ffffff\"/>\n";
  o += "<text x=\"" + num(kLeftPx) +
       "\" y=\"18\" font-size=\"14\" font-weight=\"bold\" fill=\"#222\">" + escape(title_) +
       "</text>\n";

  // ---- grid and ticks ----
  const auto xt = nice_ticks(xr.lo, xr.hi, std::max(3, static_cast<int>(pw / 80.0)));
  std::vector<double> yt;
  if (y_tick_step_) {
    for (double v = std::ceil(yr.lo / *y_tick_step_ - 1e-9) * *y_tick_step_; v <= yr.hi + 1e-9;
         v += *y_tick_step_) {
      yt.push_back(v);
    }
  } else {
    yt = nice_ticks(yr.lo, yr.hi, std::max(3, static_cast<int>(ph / 28.0)));
  }
  const double xstep = xt.size() >= 2 ? xt[1] - xt[0] : 1.0;
  const double ystep = yt.size() >= 2 ? yt[1] - yt[0] : 1.0;
  o += "<g stroke=\"#e3e3e3\" stroke-width=\"1\">";
  for (double v : xt)
    o += "<line x1=\"" + num(X(v)) + "\" y1=\"" + num(top) + "\" x2=\"" + num(X(v)) + "\" y2=\"" +
         num(top + ph) + "\"/>";
  for (double v : yt)
    o += "<line x1=\"" + num(kLeftPx) + "\" y1=\"" + num(Y(v)) + "\" x2=\"" + num(kLeftPx + pw) +
         "\" y2=\"" + num(Y(v)) + "\"/>";
  o += "</g>\n<g fill=\"#444\">";
  for (double v : xt) {
    o += "<text x=\"" + num(X(v)) + "\" y=\"" + num(top + ph + 15) + "\" text-anchor=\"middle\">" +
         tick_label(v, xstep) + "</text>";
  }
  for (double v : yt) {
    o += "<text x=\"" + num(kLeftPx - 6) + "\" y=\"" + num(Y(v) + 4) + "\" text-anchor=\"end\">" +
         tick_label(v, ystep) + "</text>";
  }
  o += "</g>\n";
  o += "<text x=\"" + num(kLeftPx + 0.5 * pw) + "\" y=\"" + num(height_px_ - 8.0) +
       "\" text-anchor=\"middle\" fill=\"#222\">" + escape(x_label_) + "</text>\n";
  o += "<text transform=\"translate(16," + num(top + 0.5 * ph) +
       ") rotate(-90)\" text-anchor=\"middle\" fill=\"#222\">" + escape(y_label_) + "</text>\n";

  // ---- data (clipped to the plot area) ----
  o += "<g clip-path=\"url(#" + escape(id_) + "_clip)\" fill=\"none\">\n";
  for (const auto& b : bands_) {
    const double y0 = Y(std::min(yr.hi, std::max(b.lo, b.hi))),
                 y1 = Y(std::max(yr.lo, std::min(b.lo, b.hi)));
    if (y1 > y0) {
      o += "<rect x=\"" + num(kLeftPx) + "\" y=\"" + num(y0) + "\" width=\"" + num(pw) +
           "\" height=\"" + num(y1 - y0) + "\" fill=\"" + escape(b.color) + "\" fill-opacity=\"" +
           num(b.opacity) + "\" stroke=\"none\"/>\n";
    }
  }
  for (const auto& r : rects_) {
    o += "<rect x=\"" + num(X(std::min(r.x0, r.x1))) + "\" y=\"" + num(Y(std::max(r.y0, r.y1))) +
         "\" width=\"" + num(std::abs(r.x1 - r.x0) * px_per_x) + "\" height=\"" +
         num(std::abs(r.y1 - r.y0) * px_per_y) + "\" " + stroke(r.style) + "/>\n";
  }
  for (const auto& l : hlines_) {
    o += "<line x1=\"" + num(kLeftPx) + "\" y1=\"" + num(Y(l.value)) + "\" x2=\"" +
         num(kLeftPx + pw) + "\" y2=\"" + num(Y(l.value)) + "\" " + stroke(l.style) + "/>\n";
  }
  for (std::size_t vi = 0; vi < vlines_.size(); ++vi) {
    const Line& l = vlines_[vi];
    o += "<line x1=\"" + num(X(l.value)) + "\" y1=\"" + num(top) + "\" x2=\"" + num(X(l.value)) +
         "\" y2=\"" + num(top + ph) + "\" " + stroke(l.style) + "/>\n";
    if (!l.label.empty()) {
      o += "<text x=\"" + num(X(l.value) + 3) + "\" y=\"" +
           num(top + 11 + 11 * static_cast<double>(vi % 2)) + "\" font-size=\"10\" fill=\"" +
           escape(l.style.color) + "\" stroke=\"none\">" + escape(l.label) + "</text>\n";
    }
  }
  for (const auto& c : circles_) {
    o += "<ellipse cx=\"" + num(X(c.cx)) + "\" cy=\"" + num(Y(c.cy)) + "\" rx=\"" +
         num(c.r * px_per_x) + "\" ry=\"" + num(c.r * px_per_y) + "\" " + stroke(c.style) + "/>\n";
  }
  for (const auto& s : series_) {
    // Indices to draw: min/max per pixel column for time series, >= 0.75 px steps for paths.
    std::vector<std::size_t> idx;
    if (non_decreasing(s.x)) {
      idx = decimate_indices(s.x, s.y, static_cast<std::size_t>(std::max(1.0, pw)));
    } else {
      double lxp = kNanValue, lyp = kNanValue;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!(std::isfinite(s.x[i]) && std::isfinite(s.y[i]))) {
          idx.push_back(i);  // keeps the break
          lxp = lyp = kNanValue;
          continue;
        }
        const double xp = X(s.x[i]), yp = Y(s.y[i]);
        const bool last_of_run =
            i + 1 == s.x.size() || !std::isfinite(s.x[i + 1]) || !std::isfinite(s.y[i + 1]);
        if (std::isnan(lxp) || std::hypot(xp - lxp, yp - lyp) >= kMinPathStepPx || last_of_run) {
          idx.push_back(i);
          lxp = xp, lyp = yp;
        }
      }
    }
    std::string pts;
    std::size_t count = 0;
    double prev_y = 0.0;
    auto flush = [&] {
      if (count >= 2) {
        o += "<polyline points=\"" + pts + "\" " + stroke(s.style) +
             " stroke-linejoin=\"round\"/>\n";
      } else if (count == 1) {
        o += "<circle cx=\"" + pts.substr(0, pts.find(',')) + "\" cy=\"" +
             pts.substr(pts.find(',') + 1) + "\" r=\"" + num(s.style.width_px) + "\" fill=\"" +
             escape(s.style.color) + "\"/>\n";
      }
      pts.clear();
      count = 0;
    };
    std::size_t prev = static_cast<std::size_t>(-1);
    for (std::size_t i : idx) {
      const bool finite = std::isfinite(s.x[i]) && std::isfinite(s.y[i]);
      const bool gap = prev != static_cast<std::size_t>(-1) && i != prev + 1 && [&] {
        for (std::size_t k = prev + 1; k < i; ++k) {
          if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k])) return true;
        }
        return false;
      }();
      if (!finite || gap) flush();
      if (finite) {
        const double xp = X(s.x[i]), yp = Y(s.y[i]);
        if (s.step && count > 0) {
          pts += ' ';
          pts += num(xp);
          pts += ',';
          pts += num(prev_y);
        }
        if (count > 0) pts += ' ';
        pts += num(xp);
        pts += ',';
        pts += num(yp);
        ++count;
        prev_y = yp;
      }
      prev = i;
    }
    flush();
  }
  for (const auto& m : markers_) {
    const double xp = X(m.x), yp = Y(m.y);
    if (m.direction_rad) {
      o += "<line x1=\"" + num(xp) + "\" y1=\"" + num(yp) + "\" x2=\"" +
           num(xp + m.length_px * std::cos(*m.direction_rad)) + "\" y2=\"" +
           num(yp - m.length_px * std::sin(*m.direction_rad)) + "\" stroke=\"" + escape(m.color) +
           "\" stroke-width=\"2\"/>\n";
    }
    o += "<circle cx=\"" + num(xp) + "\" cy=\"" + num(yp) + "\" r=\"" + num(m.radius_px) +
         "\" fill=\"" + escape(m.color) + "\" stroke=\"#fff\" stroke-width=\"1\"/>\n";
  }
  for (const auto& t : texts_) {
    o += "<text x=\"" + num(X(t.x) + 5) + "\" y=\"" + num(Y(t.y) + t.dy_px) +
         "\" font-size=\"11\" fill=\"" + escape(t.color) + "\" stroke=\"none\">" + escape(t.text) +
         "</text>\n";
  }
  o += "</g>\n";
  o += "<rect x=\"" + num(kLeftPx) + "\" y=\"" + num(top) + "\" width=\"" + num(pw) +
       "\" height=\"" + num(ph) + "\" fill=\"none\" stroke=\"#888\" stroke-width=\"1\"/>\n";

  // ---- legend ----
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const double x = placed[i].x, y = placed[i].y;
    if (e.swatch) {
      o += "<rect x=\"" + num(x) + "\" y=\"" + num(y - 9) +
           "\" width=\"22\" height=\"10\" fill=\"" + escape(e.style.color) + "\" fill-opacity=\"" +
           num(std::max(0.25, e.style.opacity)) + "\"/>";
    } else {
      o += "<line x1=\"" + num(x) + "\" y1=\"" + num(y - 4) + "\" x2=\"" + num(x + 22) +
           "\" y2=\"" + num(y - 4) + "\" " + stroke(e.style) + "/>";
    }
    o += "<text x=\"" + num(x + 28) + "\" y=\"" + num(y) + "\" fill=\"#333\">" + escape(e.label) +
         "</text>\n";
  }
  o += "</svg>\n";
  return o;
}

}  // namespace encircle::metrics::svg
