#pragma once

// `ssme_eval init METHOD_DIR --gt G --adapter A --category C --topology T` (docs/cli.md): writes
// a method.json that LoadMethod accepts (protocol 5.7) and the sequence folders the adapter reads,
// <METHOD_DIR>/<sequence id>/meshes/, one per GT sequence (of --sequences). Side files
// (cameras.json, ...) hold the method's own numbers and are not written; the printed layout says
// which one each sequence needs.

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace ssme {

struct MethodInitOptions {
  std::string method_dir;
  std::string gt_dir;
  std::string adapter, category, topology;
  std::string name;                         // "": the folder name
  std::vector<std::string> options;         // "KEY=VALUE" (VALUE JSON, else a string)
  std::vector<std::string> sequence_globs;  // benchmark/selection.h
  bool force = false;                       // replace an existing method.json
};

struct MethodInitPlan {
  std::string method_json_path;
  nlohmann::ordered_json method_json;  // {"name", "adapter", "topology", "category", "options"}
  std::vector<std::string> sequence_folders;  // <METHOD_DIR>/<sequence id>
  std::vector<std::string> layout;            // what goes where, one line per sequence
};

// Checks everything before anything is written. UsageError: an unknown adapter or category, a bad
// or missing adapter option (screen needs y_flip and depth), a topology that is neither a file
// nor a shipped name, a name or folder that cannot be used, an existing method.json without
// `force`, a --sequences pattern that matches nothing. InputError: a GT that does not load, a
// topology file that does not parse.
MethodInitPlan PlanMethodInit(const MethodInitOptions& options);

// Creates the folders and writes method.json (atomically), then reads it back with LoadMethod.
void WriteMethodInit(const MethodInitPlan& plan);

// The plan as text: method.json and the layout per sequence.
void PrintMethodInit(const MethodInitPlan& plan, std::ostream& out);

}  // namespace ssme
