// The runner's shared passes (protocol 6.9) against EvaluatePair on the synthetic tiny tree:
// every entry of a sequence evaluated in one pass gives the record of that pair evaluated alone,
// byte for byte (its cache JSON with the images); the groups respect the memory budget; and a
// pass with one broken prediction fails that pair only, with the message EvaluatePair gives it.

#include "benchmark/runner.h"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "benchmark/result_codec.h"
#include "core/error.h"
#include "metrics/raycast.h"
#include "synthetic/generator.h"

namespace ssme {
namespace {

namespace fs = std::filesystem;

// The tiny tree, generated once per process under the build tree (wherever the test is started).
const fs::path& TinyTree() {
  static const fs::path dir = [] {
    const fs::path d = fs::path(SSME_BINARY_DIR) / "tests" / "benchmark_runner_test_work";
    fs::remove_all(d);
    synthetic::GenerateDataset(synthetic::ConfigForSize("tiny"), d.string());
    return d;
  }();
  return dir;
}

RunOptions TinyOptions(const fs::path& tree) {
  RunOptions options;
  options.gt_dir = (tree / "gt").string();
  options.pred_dir = (tree / "pred").string();
  options.out_dir = (tree / "out").string();
  options.config.num_windows = 4;
  options.config.stride = 2;  // a quarter of the pixels: the test also runs under the sanitizers
  options.config.cd_every = 5;
  options.config.heatmap_frames = {0, 6};
  options.threads = 2;
  options.quiet = true;
  return options;
}

// The pairs of the plan's first sequence.
std::vector<size_t> PairsOfFirstSequence(const RunPlan& plan) {
  std::vector<size_t> pairs;
  for (size_t i = 0; i < plan.pairs.size(); ++i) {
    if (plan.pairs[i].sequence == plan.pairs[0].sequence) pairs.push_back(i);
  }
  return pairs;
}

std::string RecordBytes(const RunPlan& plan, const SequenceResult& result) {
  return DumpJson(SequenceToJson(result, plan.region_names, true), 1);
}

TEST_CASE("a shared pass gives each pair's EvaluatePair record", "[runner]") {
  const RunPlan plan = PlanRun(TinyOptions(TinyTree()));
  const std::vector<size_t> group = PairsOfFirstSequence(plan);
  REQUIRE(group.size() >= 9);  // the simulated trackers and their smoothed entries
  const std::vector<PairOutcome> shared = EvaluateSharedPass(plan, group, 2);
  REQUIRE(shared.size() == group.size());
  for (size_t j = 0; j < group.size(); ++j) {
    const PlannedPair& pair = plan.pairs[group[j]];
    INFO("entry " << plan.entries[pair.entry].method.id);
    CHECK(shared[j].problem.empty());
    REQUIRE(shared[j].result.has_value());
    CHECK(shared[j].result->error_maps.size() == 2);
    CHECK(RecordBytes(plan, *shared[j].result) == RecordBytes(plan, EvaluatePair(plan, pair, 1)));
  }
}

TEST_CASE("shared-pass groups follow the memory budget", "[runner]") {
  const RunPlan plan = PlanRun(TinyOptions(TinyTree()));
  const std::vector<size_t> pairs = PairsOfFirstSequence(plan);
  // The tiny tree is small: one group holds every entry.
  const std::vector<std::vector<size_t>> groups = SharedPassGroups(plan, pairs, {});
  REQUIRE(groups.size() == 1);
  CHECK(groups[0] == pairs);
  // A pair's estimate: the ring of its prediction (max(N_H + 1, 32) slots) and its two maps.
  const PlannedPair& pair = plan.pairs[pairs[0]];
  const size_t vertices = plan.entries[pair.entry].topology.num_vertices;
  const SampleGrid grid(plan.gt.definition.width, plan.gt.definition.height, plan.config.stride);
  CHECK(SharedPassBytes(plan, pair, {}) ==
        vertices * 3 * (2 * 32 + 8) * sizeof(double) + 2 * grid.Size() * 8);
  ExportOptions flows;
  flows.flo = true;
  CHECK(SharedPassBytes(plan, pair, flows) ==
        SharedPassBytes(plan, pair, {}) + 2 * grid.Size() * 16);

  // Many entries: groups of at most kMaxSharedEntries, in order, covering every pair once.
  std::vector<size_t> many;
  for (int k = 0; k < 3; ++k) many.insert(many.end(), pairs.begin(), pairs.end());
  const std::vector<std::vector<size_t>> split = SharedPassGroups(plan, many, {});
  std::vector<size_t> joined;
  for (const std::vector<size_t>& g : split) {
    CHECK(g.size() <= kMaxSharedEntries);
    joined.insert(joined.end(), g.begin(), g.end());
  }
  CHECK(joined == many);
  CHECK(split.size() == (many.size() + kMaxSharedEntries - 1) / kMaxSharedEntries);
}

TEST_CASE("a broken prediction in a shared pass fails its pair only", "[runner]") {
  const fs::path tree = TinyTree().parent_path() / "benchmark_runner_test_broken";
  fs::remove_all(tree);
  fs::copy(TinyTree(), tree, fs::copy_options::recursive);
  RunPlan plan = PlanRun(TinyOptions(tree));
  const std::vector<size_t> group = PairsOfFirstSequence(plan);
  // A non-finite vertex in one frame of flowface_like: found while the pass reads that frame.
  size_t broken = group.size();
  for (size_t j = 0; j < group.size(); ++j) {
    if (plan.entries[plan.pairs[group[j]].entry].method.id == "flowface_like") broken = j;
  }
  REQUIRE(broken < group.size());
  const std::string& sequence_id =
      plan.gt.sequences[plan.pairs[group[broken]].sequence].definition.id;
  const std::string& frame =
      plan.gt.sequences[plan.pairs[group[broken]].sequence].definition.frames[3];
  const fs::path obj = tree / "pred" / "flowface_like" / sequence_id / "meshes" / (frame + ".obj");
  REQUIRE(fs::is_regular_file(obj));
  std::string text;
  {
    std::ifstream in(obj);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const size_t at = text.find("\nv ");
  REQUIRE(at != std::string::npos);
  text.replace(at + 1, text.find('\n', at + 1) - at - 1, "v nan 0 0");
  std::ofstream(obj) << text;

  const std::vector<PairOutcome> shared = EvaluateSharedPass(plan, group, 2);
  REQUIRE(shared.size() == group.size());
  std::string alone_problem;
  try {
    EvaluatePair(plan, plan.pairs[group[broken]], 1);
  } catch (const InputError& e) {
    alone_problem = e.what();
  }
  REQUIRE_THAT(alone_problem, Catch::Contains("not finite"));
  // The others are evaluated alone after the failed pass: EvaluatePair's records, by construction
  // (the first test case shows that these equal the shared pass's).
  for (size_t j = 0; j < group.size(); ++j) {
    INFO("entry " << plan.entries[plan.pairs[group[j]].entry].method.id);
    if (j == broken) {
      CHECK_FALSE(shared[j].result.has_value());
      CHECK(shared[j].problem == alone_problem);
    } else {
      CHECK(shared[j].problem.empty());
      REQUIRE(shared[j].result.has_value());
      CHECK(shared[j].result->regions.size() == plan.region_names.size());
    }
  }
}

}  // namespace
}  // namespace ssme
