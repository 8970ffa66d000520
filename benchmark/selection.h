#pragma once

// What a run (or `ssme_eval check`) takes from --gt and --pred: the method folders of --pred, the
// --sequences / --methods selections (glob patterns, fnmatch(3)), and the subfolders of a method
// folder that name no GT sequence. Nothing found is dropped silently: a folder that cannot be read
// is an InputError naming it, a folder without method.json is listed as ignored, and one laid out
// like a method (a subfolder with meshes/) is listed apart so that the program can say so even
// with --quiet (protocol 6.1).

#include <string>
#include <vector>

#include "adapters/ground_truth.h"

namespace ssme {

// Whether `name` matches one of `globs` (fnmatch(3), no flags); true when `globs` is empty.
bool MatchesAnyGlob(const std::string& name, const std::vector<std::string>& globs);

// Keeps the GT sequences whose id matches one of `globs` (all when empty), in benchmark.json
// order. UsageError when a pattern matches no sequence id, listing the ids.
void SelectSequences(const std::vector<std::string>& globs, GtDataset* gt);

struct PredictionFolders {
  std::vector<std::string> methods;  // method folders (with method.json), sorted
  std::vector<std::string> ignored;  // names of the subfolders without method.json, sorted
  // The paths of the ignored folders laid out like a method: a subfolder of theirs has meshes/.
  std::vector<std::string> unlisted_methods;
};

// The method folders of --pred: the folder itself if it has method.json, else its subfolders that
// have one, those whose name matches `method_globs` (all when empty). InputError when --pred or a
// subfolder cannot be read, is a symbolic-link loop or a dangling link, when a method.json is not a
// regular file, or when no method folder is found. UsageError when a pattern matches no method
// folder.
PredictionFolders FindPredictionFolders(const std::string& pred_dir,
                                        const std::vector<std::string>& method_globs);

// A subfolder of a method folder that is no GT sequence id (e.g. named after the segment), with the
// GT id closest to its name (core/closest_name.h).
struct ForeignFolder {
  std::string path;
  std::string closest_id;
};

// The subfolders of `method_dir` whose name is none of `gt_ids`, except the folder holding the
// method's topology file (`topology_reference`, a path relative to the method folder). InputError
// when the folder cannot be listed.
std::vector<ForeignFolder> ForeignSequenceFolders(const std::string& method_dir,
                                                  const std::vector<std::string>& gt_ids,
                                                  const std::string& topology_reference);

// "<path>: matches no GT sequence (closest GT id: \"<id>\")".
std::string ForeignFolderMessage(const ForeignFolder& folder);

}  // namespace ssme
