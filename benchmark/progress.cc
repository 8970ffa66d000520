#include "benchmark/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace ssme {

Progress::Mode Progress::ModeFor(bool quiet, std::FILE* stream) {
  if (quiet) return Mode::kQuiet;
  return ::isatty(::fileno(stream)) ? Mode::kBar : Mode::kPlain;
}

Progress::Progress(std::ostream& out, Mode mode, double total_work, size_t total_items)
    : out_(out),
      mode_(mode),
      total_work_(total_work),
      total_items_(total_items),
      start_(std::chrono::steady_clock::now()),
      item_start_(start_) {}

double Progress::Elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::Begin(const std::string& label) {
  item_start_ = std::chrono::steady_clock::now();
  if (mode_ == Mode::kBar) Draw(label);
}

void Progress::Finish(const std::string& label, double work, bool cached) {
  Record(label, work, cached,
         std::chrono::duration<double>(std::chrono::steady_clock::now() - item_start_).count());
}

void Progress::FinishPass(const std::vector<std::string>& labels, const std::vector<double>& work,
                          double seconds) {
  double total = 0;
  for (double w : work) total += w;
  for (size_t i = 0; i < labels.size(); ++i) {
    const double share = total > 0 ? work.at(i) / total : 1.0 / static_cast<double>(labels.size());
    Record(labels[i], work.at(i), false, seconds * share);
  }
}

void Progress::Record(const std::string& label, double work, bool cached, double seconds) {
  done_work_ += work;
  ++done_items_;
  if (!cached) {
    computed_work_ += work;
    computed_seconds_ += seconds;
  }
  if (mode_ == Mode::kPlain) {
    const double remaining = total_work_ - done_work_;
    const std::string eta =
        computed_work_ > 0 ? FormatDuration(remaining * computed_seconds_ / computed_work_) : "?";
    out_ << fmt::format("[{}/{}] {} {} ({:.1f} s), ETA {}\n", done_items_, total_items_, label,
                        cached ? "cached" : "done", seconds, eta)
         << std::flush;
  } else if (mode_ == Mode::kBar) {
    Draw(label);
  }
}

void Progress::Draw(const std::string& label) {
  const double fraction = total_work_ > 0 ? done_work_ / total_work_ : 1.0;
  const double remaining = total_work_ - done_work_;
  const std::string eta =
      computed_work_ > 0 ? FormatDuration(remaining * computed_seconds_ / computed_work_) : "?";
  std::string shown = label;
  if (shown.size() > 40) shown = shown.substr(0, 37) + "...";
  out_ << fmt::format("\r{} {:3.0f}% {}/{} ETA {} elapsed {} {:<40}", RenderBar(fraction, 30),
                      100 * fraction, done_items_, total_items_, eta, FormatDuration(Elapsed()),
                      shown)
       << std::flush;
}

void Progress::Done() {
  if (mode_ == Mode::kBar) out_ << "\n" << std::flush;
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long total = std::lround(seconds);
  const long h = total / 3600, m = (total / 60) % 60, s = total % 60;
  if (h > 0) return fmt::format("{}h{:02d}m{:02d}s", h, m, s);
  if (m > 0) return fmt::format("{}m{:02d}s", m, s);
  return fmt::format("{}s", s);
}

std::string RenderBar(double fraction, int width) {
  if (!(fraction >= 0)) fraction = 0;
  fraction = std::min(fraction, 1.0);
  const int filled = static_cast<int>(std::floor(fraction * width + 1e-9));
  return "[" + std::string(filled, '#') + std::string(width - filled, '.') + "]";
}

}  // namespace ssme
