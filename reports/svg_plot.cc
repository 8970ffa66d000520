#include "reports/svg_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace ssme {

std::string SvgText(double x, double y, const std::string& text, const std::string& attrs) {
  return fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" {}>{}</text>", x, y, attrs, HtmlEscape(text));
}

std::string SvgAxes(const PlotFrame& f, const std::vector<double>& x_ticks, double x_max,
                    const std::vector<double>& y_ticks, const std::string& x_label,
                    const std::string& y_label, const std::string& title,
                    const std::vector<std::string>* x_names) {
  std::string out;
  const double y_max = y_ticks.back();
  out +=
      fmt::format("<line class=\"axis\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>",
                  f.x0(), f.y0(), f.x1(), f.y0());
  out +=
      fmt::format("<line class=\"axis\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>",
                  f.x0(), f.y0(), f.x0(), f.y1());
  for (double y : y_ticks) {
    const double py = f.y0() - (f.y0() - f.y1()) * y / y_max;
    out += fmt::format(
        "<line class=\"grid\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>", f.x0(),
        py, f.x1(), py);
    out += SvgText(f.x0() - 5, py + 4, fmt::format("{:g}", y), "text-anchor=\"end\"");
  }
  for (size_t i = 0; i < x_ticks.size(); ++i) {
    const double px = f.x0() + (f.x1() - f.x0()) * x_ticks[i] / x_max;
    out += fmt::format(
        "<line class=\"axis\" x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\"/>", px,
        f.y0(), px, f.y0() + 4);
    const std::string label = x_names ? (*x_names)[i] : fmt::format("{:g}", x_ticks[i]);
    out += SvgText(px, f.y0() + 16, label, "text-anchor=\"middle\"");
  }
  out += SvgText((f.x0() + f.x1()) / 2, f.height - 8, x_label, "text-anchor=\"middle\"");
  out += SvgText(14, (f.y0() + f.y1()) / 2, y_label,
                 fmt::format("text-anchor=\"middle\" transform=\"rotate(-90 14 {:.1f})\"",
                             (f.y0() + f.y1()) / 2));
  out += SvgText((f.x0() + f.x1()) / 2, 18, title, "text-anchor=\"middle\" class=\"title\"");
  return out;
}

std::string HtmlEscape(const std::string& text) {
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

std::vector<double> NiceTicks(double max_value, int target) {
  if (!(max_value > 0) || !std::isfinite(max_value)) return {0, 1};
  const double raw = max_value / std::max(target, 1);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * power;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (int k = 0;; ++k) {
    const double tick = k * step;
    ticks.push_back(tick);
    if (tick >= max_value * (1 - 1e-12)) break;
  }
  return ticks;
}

}  // namespace ssme
