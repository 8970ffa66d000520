#include "benchmark/method_init.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "benchmark/result_codec.h"
#include "benchmark/selection.h"
#include "core/error.h"
#include "io/file_io.h"
#include "regions/shipped.h"

namespace ssme {
namespace fs = std::filesystem;

namespace {

// "KEY=VALUE": VALUE as JSON (2, true, "H"), else as a string (H, larger-is-closer).
std::pair<std::string, nlohmann::ordered_json> ParseOptionArgument(const std::string& text) {
  const size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw UsageError(fmt::format(
        "--option takes KEY=VALUE (e.g. y_flip=H, temporal_sigma=2), not \"{}\"", text));
  }
  const std::string key = text.substr(0, equals), value = text.substr(equals + 1);
  nlohmann::ordered_json parsed = nlohmann::ordered_json::parse(value, nullptr, false);
  if (parsed.is_discarded()) parsed = value;
  return {key, parsed};
}

// The method.json value of --topology: a file as a path relative to the method folder when it
// lies inside it, else absolute; otherwise a shipped name as given (protocol 5.14).
std::string TopologyReference(const std::string& topology, const std::string& method_dir) {
  std::error_code ec;
  if (fs::is_regular_file(topology, ec)) {
    const fs::path file = fs::weakly_canonical(fs::absolute(topology), ec);
    const fs::path dir = fs::weakly_canonical(fs::absolute(method_dir), ec);
    const fs::path relative = file.lexically_relative(dir);
    const bool inside = !relative.empty() && *relative.begin() != "..";
    ReadTopologyJson(file.string());  // InputError when it does not parse
    return inside ? relative.generic_string() : file.string();
  }
  try {
    ReadTopologyJson(ResolveTopologyPath(topology, method_dir, "--topology"));
  } catch (const InputError&) {
    std::string names;
    for (const std::string& name : ShippedTopologyNames())
      names += (names.empty() ? "" : ", ") + name;
    throw UsageError(fmt::format(
        "--topology {} is neither a file nor a shipped descriptor ({}); a descriptor for a new "
        "topology: ssme_topology transfer --mesh NEUTRAL.obj --name NAME --out NAME.json "
        "(docs/protocol.md 5.14)",
        topology, names));
  }
  return topology;
}

}  // namespace

MethodInitPlan PlanMethodInit(const MethodInitOptions& options) {
  const std::vector<std::string> adapters = AdapterNames();
  if (std::find(adapters.begin(), adapters.end(), options.adapter) == adapters.end()) {
    std::string valid;
    for (const std::string& a : adapters) valid += (valid.empty() ? "" : ", ") + a;
    throw UsageError(fmt::format("--adapter {} is unknown (valid: {}; docs/adapters.md)",
                                 options.adapter, valid));
  }
  if (options.category != "single-image" && options.category != "sequence") {
    throw UsageError(
        fmt::format("--category must be single-image or sequence, not \"{}\"", options.category));
  }
  fs::path normal = fs::path(options.method_dir).lexically_normal();
  if (normal.filename().empty()) normal = normal.parent_path();
  const std::string folder = normal.filename().string();
  if (const std::string reason = UnsafeFileNameReason(folder); !reason.empty()) {
    throw UsageError(
        fmt::format("{}: the method folder name cannot be used ({})", options.method_dir, reason));
  }
  const std::string name = options.name.empty() ? folder : options.name;
  if (const std::string reason = UnsafeDisplayNameReason(name); !reason.empty()) {
    throw UsageError(fmt::format("--name \"{}\" cannot be used ({})", name, reason));
  }
  MethodInitPlan plan;
  plan.method_json_path = (fs::path(options.method_dir) / "method.json").string();
  std::error_code ec;
  if (!options.force && fs::exists(plan.method_json_path, ec)) {
    throw UsageError(fmt::format("{} exists; --force replaces it", plan.method_json_path));
  }
  nlohmann::ordered_json method_options = nlohmann::ordered_json::object();
  for (const std::string& text : options.options) {
    auto [key, value] = ParseOptionArgument(text);
    method_options[key] = value;
  }
  const std::vector<std::string> problems =
      MethodOptionProblems(options.adapter, method_options, "--option");
  if (!problems.empty()) {
    std::string message;
    for (const std::string& problem : problems) message += (message.empty() ? "" : "; ") + problem;
    throw UsageError(message + " (--option KEY=VALUE, docs/adapters.md)");
  }
  plan.method_json = {{"name", name},
                      {"adapter", options.adapter},
                      {"topology", TopologyReference(options.topology, options.method_dir)},
                      {"category", options.category},
                      {"options", method_options}};

  GtDataset gt = LoadGroundTruth(options.gt_dir);
  SelectSequences(options.sequence_globs, &gt);
  const std::string side = LayoutOfAdapter(options.adapter).side_file;
  for (const GtSequence& sequence : gt.sequences) {
    const fs::path dir = fs::path(options.method_dir) / sequence.definition.id;
    plan.sequence_folders.push_back(dir.string());
    const std::vector<std::string>& frames = sequence.definition.frames;
    std::string line = fmt::format("{}/meshes/<frame>.obj or .ply for its {} frames ({} .. {})",
                                   dir.string(), frames.size(), frames.front(), frames.back());
    if (!side.empty()) line += fmt::format(", and {}/{}", dir.string(), side);
    plan.layout.push_back(line);
  }
  return plan;
}

void WriteMethodInit(const MethodInitPlan& plan) {
  for (const std::string& dir : plan.sequence_folders) {
    std::error_code ec;
    fs::create_directories(fs::path(dir) / "meshes", ec);
    if (ec) throw UsageError(fmt::format("cannot create folder {}/meshes: {}", dir, ec.message()));
  }
  WriteFileAtomic(plan.method_json_path, DumpJson(plan.method_json, 1));
  LoadMethod(fs::path(plan.method_json_path).parent_path().string());
}

void PrintMethodInit(const MethodInitPlan& plan, std::ostream& out) {
  const std::string adapter = plan.method_json.at("adapter").get<std::string>();
  out << fmt::format("{}: {}\n", plan.method_json_path, plan.method_json.dump());
  out << fmt::format("{} sequence folders; the {} adapter reads (docs/protocol.md {}):\n",
                     plan.sequence_folders.size(), adapter,
                     LayoutOfAdapter(adapter).protocol_section);
  for (const std::string& line : plan.layout) out << "  " << line << "\n";
  out << std::flush;
}

}  // namespace ssme
