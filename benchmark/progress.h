#pragma once

// Progress of a run on stderr: a one-line bar with ETA redrawn with '\r' when the
// stream is a terminal, one plain line per finished (entry, sequence) pair otherwise (logs of
// cluster jobs), nothing with --quiet. Work is counted in GT frames, so the ETA weighs long
// sequences more; cached pairs are counted as done but not in the rate.

#include <chrono>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

namespace ssme {

class Progress {
 public:
  enum class Mode { kQuiet, kPlain, kBar };

  // kQuiet if quiet, kBar if `stream` is a terminal (isatty), else kPlain.
  static Mode ModeFor(bool quiet, std::FILE* stream);

  Progress(std::ostream& out, Mode mode, double total_work, size_t total_items);

  // Shows which pair is being evaluated (bar mode only).
  void Begin(const std::string& label);
  // A pair finished: `work` frames, computed (false) or taken from the cache (true).
  void Finish(const std::string& label, double work, bool cached);
  // The pairs `labels` of one shared pass (protocol 6.9) finished, `seconds` after its Begin: each
  // is counted as computed in `seconds` split in proportion to its work, so that the rate and the
  // ETA are those of the pairs timed one by one.
  void FinishPass(const std::vector<std::string>& labels, const std::vector<double>& work,
                  double seconds);
  // Ends the bar line.
  void Done();

 private:
  void Record(const std::string& label, double work, bool cached, double seconds);
  void Draw(const std::string& label);
  double Elapsed() const;

  std::ostream& out_;
  Mode mode_;
  double total_work_;
  size_t total_items_;
  double done_work_ = 0;
  double computed_work_ = 0;
  double computed_seconds_ = 0;
  size_t done_items_ = 0;
  std::chrono::steady_clock::time_point start_, item_start_;
};

// "1h02m03s", "4m05s", "12s"; "?" for a negative or non-finite value.
std::string FormatDuration(double seconds);
// "[#####.....]" with `width` cells; fraction clamped to [0, 1].
std::string RenderBar(double fraction, int width);

}  // namespace ssme
