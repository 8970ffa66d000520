#include "benchmark/selection.h"

#include <fmt/format.h>
#include <fnmatch.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <set>

#include "core/closest_name.h"
#include "core/error.h"
#include "io/file_io.h"

namespace ssme {
namespace fs = std::filesystem;

namespace {

std::string JoinSelected(const std::vector<std::string>& names, size_t max_shown) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < max_shown; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > max_shown) out += fmt::format(", ... ({} more)", names.size() - max_shown);
  return out;
}

// UsageError naming the pattern of `globs` that matches none of `names`.
void RequireEveryGlobMatches(const std::vector<std::string>& globs,
                             const std::vector<std::string>& names, const std::string& option,
                             const std::string& what) {
  for (const std::string& glob : globs) {
    const bool any = std::any_of(names.begin(), names.end(), [&](const std::string& name) {
      return ::fnmatch(glob.c_str(), name.c_str(), 0) == 0;
    });
    if (!any) {
      throw UsageError(fmt::format("{} \"{}\" matches none of the {} ({})", option, glob, what,
                                   JoinSelected(names, 20)));
    }
  }
}

// InputError "<path>: <problem> (expected <what>)" unless `path` is a listable folder.
void RequireReadableFolder(const fs::path& path, const std::string& what) {
  const FolderProbe probe = ProbeFolder(path.string());
  if (probe.kind == FolderProbe::Kind::kAbsent) {
    throw InputError(fmt::format("{}: {} does not exist", path.string(), what));
  }
  if (probe.kind == FolderProbe::Kind::kProblem) {
    throw InputError(fmt::format("{}: {} (expected {})", path.string(), probe.problem, what));
  }
}

// Whether `folder` holds a method.json; InputError when that cannot be told (an unreadable folder)
// or method.json is not a regular file.
bool HasMethodJson(const fs::path& folder) {
  const fs::path path = folder / "method.json";
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec && ec.value() != ENOENT) {
    throw InputError(fmt::format("{}: cannot be read ({})", path.string(), ec.message()));
  }
  if (!fs::exists(status)) return false;
  if (!fs::is_regular_file(status)) {
    throw InputError(fmt::format("{}: not a regular file", path.string()));
  }
  return true;
}

// A folder without method.json that is laid out like a method: a subfolder with meshes/.
bool LooksLikeMethod(const fs::path& folder) {
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(folder, ec)) {
    std::error_code item_ec;
    if (item.is_directory(item_ec) && fs::is_directory(item.path() / "meshes", item_ec)) {
      return true;
    }
  }
  return false;
}

}  // namespace

bool MatchesAnyGlob(const std::string& name, const std::vector<std::string>& globs) {
  if (globs.empty()) return true;
  return std::any_of(globs.begin(), globs.end(), [&](const std::string& glob) {
    return ::fnmatch(glob.c_str(), name.c_str(), 0) == 0;
  });
}

void SelectSequences(const std::vector<std::string>& globs, GtDataset* gt) {
  if (globs.empty()) return;
  std::vector<std::string> ids;
  for (const GtSequence& sequence : gt->sequences) ids.push_back(sequence.definition.id);
  RequireEveryGlobMatches(globs, ids, "--sequences", "GT sequence ids");
  std::vector<GtSequence> kept;
  for (GtSequence& sequence : gt->sequences) {
    if (MatchesAnyGlob(sequence.definition.id, globs)) kept.push_back(std::move(sequence));
  }
  gt->sequences = std::move(kept);
}

PredictionFolders FindPredictionFolders(const std::string& pred_dir,
                                        const std::vector<std::string>& method_globs) {
  RequireReadableFolder(pred_dir, "the prediction folder");
  PredictionFolders found;
  std::vector<std::string> candidates;  // every method folder name, for the --methods message
  auto folder_name = [](const fs::path& path) {
    fs::path normal = path.lexically_normal();
    if (normal.filename().empty()) normal = normal.parent_path();
    std::error_code ec;
    if (normal.filename().empty() || normal.filename() == "." || normal.filename() == "..") {
      normal = fs::absolute(normal, ec).lexically_normal();
    }
    return normal.filename().string();
  };
  if (HasMethodJson(pred_dir)) {
    candidates.push_back(folder_name(pred_dir));
    if (MatchesAnyGlob(candidates.back(), method_globs)) found.methods.push_back(pred_dir);
  } else {
    std::error_code ec;
    for (const auto& item : fs::directory_iterator(pred_dir, ec)) {
      const fs::path path = item.path();
      std::error_code item_ec;
      const fs::file_status status = fs::status(path, item_ec);
      if (item_ec) {
        // A link that loops or leads nowhere may be a method folder gone wrong: never skipped.
        const FolderProbe probe = ProbeFolder(path.string());
        throw InputError(fmt::format(
            "{}: {}", path.string(),
            probe.problem.empty() ? "cannot be read (" + item_ec.message() + ")" : probe.problem));
      }
      if (!fs::is_directory(status)) continue;  // README, scripts, ...
      RequireReadableFolder(path, "a method folder");
      const std::string name = path.filename().string();
      if (HasMethodJson(path)) {
        candidates.push_back(name);
        if (MatchesAnyGlob(name, method_globs)) found.methods.push_back(path.string());
      } else if (MatchesAnyGlob(name, method_globs)) {
        found.ignored.push_back(name);
        if (LooksLikeMethod(path)) found.unlisted_methods.push_back(path.string());
      }
    }
    if (ec) {
      throw InputError(fmt::format("{}: cannot be listed ({})", pred_dir, ec.message()));
    }
  }
  std::sort(found.methods.begin(), found.methods.end());
  std::sort(found.ignored.begin(), found.ignored.end());
  std::sort(found.unlisted_methods.begin(), found.unlisted_methods.end());
  std::sort(candidates.begin(), candidates.end());
  if (candidates.empty()) {
    std::string hint;
    if (!found.unlisted_methods.empty()) {
      hint = fmt::format(
          "; {} look like method folders without method.json (write one with "
          "ssme_eval init)",
          JoinSelected(found.unlisted_methods, 10));
    }
    throw InputError(
        fmt::format("{}: no method.json here and no subfolder with one (protocol 5: "
                    "<pred>/<method>/method.json){}",
                    pred_dir, hint));
  }
  RequireEveryGlobMatches(method_globs, candidates, "--methods", "method folders");
  return found;
}

std::vector<ForeignFolder> ForeignSequenceFolders(const std::string& method_dir,
                                                  const std::vector<std::string>& gt_ids,
                                                  const std::string& topology_reference) {
  const std::set<std::string> ids(gt_ids.begin(), gt_ids.end());
  // A topology given as "topologies/x.json" lives in a folder of the method: not a sequence.
  const fs::path topology(topology_reference);
  const std::string topology_folder =
      topology.has_parent_path() ? topology.begin()->string() : std::string();
  std::vector<ForeignFolder> foreign;
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(method_dir, ec)) {
    std::error_code item_ec;
    const bool is_folder = item.is_directory(item_ec);
    if (item_ec && item_ec.value() != ENOENT) {
      const FolderProbe probe = ProbeFolder(item.path().string());
      throw InputError(fmt::format("{}: {}", item.path().string(),
                                   probe.problem.empty() ? item_ec.message() : probe.problem));
    }
    if (!is_folder) continue;
    const std::string name = item.path().filename().string();
    if (ids.count(name) || name == topology_folder) continue;
    foreign.push_back({item.path().string(), ClosestName(name, gt_ids)});
  }
  if (ec) throw InputError(fmt::format("{}: cannot be listed ({})", method_dir, ec.message()));
  std::sort(foreign.begin(), foreign.end(),
            [](const ForeignFolder& a, const ForeignFolder& b) { return a.path < b.path; });
  return foreign;
}

std::string ForeignFolderMessage(const ForeignFolder& folder) {
  return fmt::format("{}: matches no GT sequence (closest GT id: \"{}\")", folder.path,
                     folder.closest_id);
}

}  // namespace ssme
