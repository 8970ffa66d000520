#pragma once

// `ssme_eval check` (docs/cli.md): validates a prediction tree against the GT without evaluating,
// and reports every problem at once instead of the first: per method folder, each missing or
// unknown method.json field (with the values it takes), each subfolder that names no GT sequence
// (with the closest GT id), each missing frame, each file the adapter would refuse (file and line),
// and topology problems (with how to make a descriptor). It reads every predicted mesh and side
// file, as an evaluation would, but casts no ray.
//
// A missing frame is a problem here (evaluation lists it and goes on, protocol 2.9): the check is
// for finding what is not as intended. With allow_missing, missing frames, sequences without a
// matched frame and stray folders are warnings, as an evaluation with --allow-missing treats them.

#include <ostream>
#include <string>
#include <vector>

namespace ssme {

struct CheckOptions {
  std::string gt_dir, pred_dir;
  std::vector<std::string> sequence_globs, method_globs;  // benchmark/selection.h
  std::string cd_alignment = "similarity";  // keypoints7 are needed unless "none" (protocol 3.1)
  bool strict = false;                      // sanity-check warnings are problems (--strict)
  bool allow_missing = false;
};

struct MethodCheckReport {
  std::string dir;    // the method folder
  std::string label;  // "<folder> \"<name>\" [category, adapter ...]" when method.json loads
  std::vector<std::string> problems;  // one line each, naming the file (and line, frame)
  std::vector<std::string> warnings;
  size_t sequences = 0, frames = 0, matched = 0;  // over the checked GT sequences
};

struct TreeCheckReport {
  std::string gt_name;
  size_t sequences = 0, frames = 0;   // selected GT sequences
  std::vector<std::string> ignored;   // subfolders of --pred without method.json, not methods
  std::vector<std::string> problems;  // tree level: folders laid out like a method without one
  std::vector<MethodCheckReport> methods;
  size_t NumProblems() const;
};

// InputError for a GT that does not load (as an evaluation); UsageError for a bad option or a
// pattern that matches nothing. Problems of the predictions are in the report, never thrown.
TreeCheckReport CheckPredictionTree(const CheckOptions& options);

// The report as text: per method its problems and warnings, or "ok" with its frame counts, then
// the totals.
void PrintTreeCheck(const TreeCheckReport& report, std::ostream& out);

}  // namespace ssme
