// The synthetic benchmark shows what the paper shows, through the real adapters and
// the SSME engine: per-frame jitter raises SSME_1 over the temporally smoothed entry; drift makes
// SSME_h grow with h; the FlowFace-like tracker ranks first; a tracker whose topology has no ears
// gets a null ("-") ears SSME; the detector failure shows up as missing frames.

#include <catch2/catch.hpp>
#include <filesystem>
#include <map>
#include <optional>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "metrics/ssme.h"
#include "synthetic/generator.h"

namespace ssme::synthetic {
namespace {

namespace fs = std::filesystem;

struct EntryResult {
  std::string category;
  // Per region, per sequence.
  std::map<std::string, std::vector<SsmeRegionResult>> regions;
  std::vector<size_t> missing_per_sequence;
};

// Mean over sequences of SSME_h (h = 1-based) where defined, like protocol 4.
std::optional<double> MeanSsmeH(const std::vector<SsmeRegionResult>& seqs, int h) {
  double sum = 0;
  int n = 0;
  for (const auto& r : seqs) {
    if (r.ssme_h[h - 1]) {
      sum += *r.ssme_h[h - 1];
      ++n;
    }
  }
  if (n == 0) return std::nullopt;
  return sum / n;
}

std::optional<double> MeanSsmeBar(const std::vector<SsmeRegionResult>& seqs, int num_windows) {
  double sum = 0;
  int n = 0;
  for (int h = 1; h <= num_windows; ++h) {
    if (auto v = MeanSsmeH(seqs, h)) {
      sum += *v;
      ++n;
    }
  }
  if (n == 0) return std::nullopt;
  return sum / n;
}

class Fixture {
 public:
  static const Fixture& Get() {
    static const Fixture fixture;
    return fixture;
  }
  std::map<std::string, EntryResult> entries;  // by entry id
  int num_windows = 20;

 private:
  Fixture() {
    SynthConfig config = ConfigForSize("demo");
    config.scale = 0.125;  // 167 x 256: fast, still about 20k face pixels per frame
    config.num_frames = 45;
    const fs::path dir = fs::path(SSME_BINARY_DIR) / "synthetic_test_tmp" / "behaviour";
    fs::remove_all(dir);
    GenerateDataset(config, dir.string());
    const GtDataset gt = LoadGroundTruth((dir / "gt").string());
    SsmeOptions options;
    options.num_windows = num_windows;
    for (const std::string& folder : TrackerFolders()) {
      for (const MethodEntry& entry : LoadMethod((dir / "pred" / folder).string())) {
        EntryResult& result = entries[entry.method.id];
        result.category = entry.method.category;
        for (size_t s = 0; s < gt.sequences.size(); ++s) {
          const PredictionSequence pred = OpenPrediction(entry, gt, s);
          SsmeInput input;
          input.gt = gt.sequences[s].source.get();
          input.pred = pred.source.get();
          input.width = gt.definition.width;
          input.height = gt.definition.height;
          input.gt_vertex_regions = gt.topology.VertexRegionMasks();
          for (const std::string& name : gt.topology.region_names) {
            input.regions.push_back({name, entry.topology.HasRegion(name)});
          }
          const SsmeSequenceResult r = ComputeSsme(input, options);
          for (const SsmeRegionResult& region : r.regions) {
            result.regions[region.name].push_back(region);
          }
          result.missing_per_sequence.push_back(pred.missing_frames.size());
        }
      }
    }
  }
};

TEST_CASE("every method folder yields its entries", "[synthetic][e2e]") {
  const auto& f = Fixture::Get();
  for (const char* id :
       {"flowface_like", "deca_like", "deca_like_smoothed", "3ddfa_like", "3ddfa_like_smoothed",
        "prnet_like", "mpt_like", "hrn_like", "hrn_like_smoothed"}) {
    INFO(id);
    REQUIRE(f.entries.count(id) == 1);
  }
  CHECK(f.entries.at("deca_like").category == "single-image");
  CHECK(f.entries.at("deca_like_smoothed").category == "sequence");
  CHECK(f.entries.at("flowface_like").category == "sequence");
}

TEST_CASE("per-frame jitter raises SSME_1 over the smoothed entry", "[synthetic][e2e]") {
  const auto& f = Fixture::Get();
  for (const std::string id : {"deca_like", "3ddfa_like", "hrn_like"}) {
    INFO(id);
    const auto& raw = f.entries.at(id).regions.at("face");
    const auto& smooth = f.entries.at(id + "_smoothed").regions.at("face");
    const auto raw1 = MeanSsmeH(raw, 1), smooth1 = MeanSsmeH(smooth, 1);
    REQUIRE(raw1);
    REQUIRE(smooth1);
    INFO("SSME_1 raw " << *raw1 << " smoothed " << *smooth1);
    CHECK(*raw1 > 1.5 * *smooth1);
    CHECK(*MeanSsmeBar(raw, f.num_windows) > *MeanSsmeBar(smooth, f.num_windows));
    // Jitter is frame-to-frame: the raw SSME_h is nearly flat in h (no drift).
    CHECK(*MeanSsmeH(raw, f.num_windows) < 2.0 * *raw1);
  }
}

TEST_CASE("a slow drift makes SSME_h grow with h", "[synthetic][e2e]") {
  const auto& f = Fixture::Get();
  const auto& mpt = f.entries.at("mpt_like").regions.at("face");
  const double h1 = *MeanSsmeH(mpt, 1), h5 = *MeanSsmeH(mpt, 5),
               hn = *MeanSsmeH(mpt, f.num_windows);
  INFO("MPT-like SSME_1 " << h1 << " SSME_5 " << h5 << " SSME_" << f.num_windows << " " << hn);
  CHECK(h5 > h1);
  CHECK(hn > h5);
  CHECK(hn > 3 * h1);
}

TEST_CASE("the FlowFace-like tracker ranks first on every region", "[synthetic][e2e]") {
  const auto& f = Fixture::Get();
  for (const std::string region : {"face", "eyes", "nose", "mouth"}) {
    const auto best = MeanSsmeBar(f.entries.at("flowface_like").regions.at(region), f.num_windows);
    REQUIRE(best);
    for (const auto& [id, e] : f.entries) {
      if (id == "flowface_like") continue;
      const auto other = MeanSsmeBar(e.regions.at(region), f.num_windows);
      INFO(region << ": flowface_like " << *best << " vs " << id << " " << (other ? *other : -1.0));
      REQUIRE(other);
      CHECK(*best < *other);
    }
  }
}

TEST_CASE("a tracker without ears gets a null ears SSME", "[synthetic][e2e]") {
  const auto& f = Fixture::Get();
  for (const std::string id : {"3ddfa_like", "prnet_like", "hrn_like", "hrn_like_smoothed"}) {
    INFO(id);
    for (const SsmeRegionResult& r : f.entries.at(id).regions.at("ears")) {
      CHECK_FALSE(r.ssme.has_value());
      CHECK_FALSE(r.null_reason.empty());
      for (const auto& v : r.ssme_h) CHECK_FALSE(v.has_value());
    }
  }
  // The FLAME-like topology models ears: seen from the side camera they get a value.
  bool flowface_ears = false;
  for (const SsmeRegionResult& r : f.entries.at("flowface_like").regions.at("ears")) {
    flowface_ears = flowface_ears || r.ssme.has_value();
  }
  CHECK(flowface_ears);
}

TEST_CASE("the detector failure leaves DECA-like frames missing", "[synthetic][e2e]") {
  const auto& f = Fixture::Get();
  const auto& deca = f.entries.at("deca_like").missing_per_sequence;
  REQUIRE(deca.size() == 3);
  CHECK(deca[0] == 0);
  CHECK(deca[1] > 0);
  CHECK(deca[1] < 45 / 2);
  for (size_t m : f.entries.at("flowface_like").missing_per_sequence) CHECK(m == 0);
}

}  // namespace
}  // namespace ssme::synthetic
