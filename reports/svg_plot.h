#pragma once

// SVG plotting primitives shared by the HTML report and the standalone figures (protocol 5.18):
// a plot's frame, text, axes with ticks, and the escaping of every input string.

#include <string>
#include <vector>

namespace ssme {

// Escapes & < > " ' for text and attribute values (HTML and SVG alike).
std::string HtmlEscape(const std::string& text);

// Tick values for an axis over [0, max_value]: multiples of 1, 2 or 5 times a power of ten, about
// `target` of them, the last >= max_value. max_value <= 0 gives {0, 1}.
std::vector<double> NiceTicks(double max_value, int target);

// A plot area inside a width x height SVG: x from x0() to x1(), y up from y0() to y1().
struct PlotFrame {
  double width = 440, height = 290;
  double left = 58, right = 12, top = 30, bottom = 46;
  double x0() const { return left; }
  double x1() const { return width - right; }
  double y0() const { return height - bottom; }
  double y1() const { return top; }
};

// A <text> element at (x, y), `text` escaped.
std::string SvgText(double x, double y, const std::string& text, const std::string& attrs = "");

// The axes of `f` with grid lines at `y_ticks` (0..y_ticks.back()), x ticks at `x_ticks` on
// [0, x_max] labelled with their value or `x_names`, the axis labels and a title on top.
std::string SvgAxes(const PlotFrame& f, const std::vector<double>& x_ticks, double x_max,
                    const std::vector<double>& y_ticks, const std::string& x_label,
                    const std::string& y_label, const std::string& title,
                    const std::vector<std::string>* x_names = nullptr);

}  // namespace ssme
