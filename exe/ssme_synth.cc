// ssme_synth --size demo|full|tiny --out DIR [--seed N] [--sequences N] [--frames N]
// ssme_synth --size demo|full|tiny --layout multiface --out DIR [--seed N] [--frames N]
// ssme_synth --write-topologies DIR
// Generates the synthetic Multiface-style subset (synthetic/README.md): by default a benchmark
// (DIR/gt with benchmark.json, DIR/pred with the simulated trackers); with --layout multiface the
// subjects as a Multiface download (m--*--GHS folders with images, no benchmark.json), the input
// of `ssme_eval prepare`. Exit codes as ssme_eval: 0 success, 2 usage error, 3 invalid input (an
// unwritable file), 1 internal error.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exception>

#include "core/error.h"
#include "synthetic/generator.h"
#include "synthetic/multiface_tree.h"

namespace ssme {

int RunSsmeSynth(int argc, char** argv) {
  CLI::App app{"Generates the synthetic Multiface-style benchmark subset"};
  std::string size = "demo", layout = "benchmark", out, topologies_dir;
  uint64_t seed = 1;
  int sequences = 0, frames = 0;
  app.add_option("--size", size, "demo | full | tiny")
      ->check(CLI::IsMember({"demo", "full", "tiny"}));
  app.add_option("--layout", layout,
                 "benchmark: DIR/gt + DIR/pred; multiface: DIR/m--*--GHS/ as a Multiface download "
                 "(KRT, frame_list.txt, tracked_mesh/, images/), for `ssme_eval prepare`")
      ->check(CLI::IsMember({"benchmark", "multiface"}))
      ->capture_default_str();
  app.add_option("--out", out, "output folder (gets gt/ and pred/, or the subject folders)");
  app.add_option("--seed", seed, "random seed (same seed, same bytes)");
  app.add_option("--sequences", sequences, "override the number of sequences")
      ->check(CLI::PositiveNumber);
  app.add_option("--frames", frames, "override the frames per sequence")
      ->check(CLI::Range(2, 100000));
  app.add_option("--write-topologies", topologies_dir,
                 "write the synthetic topology descriptors (regions/synthetic_*.json) into DIR");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (!topologies_dir.empty()) {
      ssme::synthetic::WriteTopologyDescriptors(topologies_dir);
      if (out.empty()) return 0;
    }
    if (out.empty()) throw ssme::UsageError("--out DIR is required");
    if (layout == "multiface") {
      if (sequences > 0) {
        throw ssme::UsageError("--sequences applies to --layout benchmark only");
      }
      ssme::synthetic::MultifaceTreeConfig config =
          ssme::synthetic::MultifaceTreeConfigForSize(size);
      config.seed = seed;
      if (frames > 0) config.num_frames = frames;
      const auto start = std::chrono::steady_clock::now();
      const auto subjects = ssme::synthetic::GenerateMultifaceTree(config, out);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      fmt::print(stderr,
                 "ssme_synth: {} subjects x {} segments x {} frames ({}, Multiface layout) written "
                 "to {} in {:.1f} s\n",
                 subjects.size(), config.segments_per_subject, config.num_frames, config.size, out,
                 seconds);
      return 0;
    }
    ssme::synthetic::SynthConfig config = ssme::synthetic::ConfigForSize(size);
    config.seed = seed;
    if (sequences > 0) config.num_sequences = sequences;
    if (frames > 0) config.num_frames = frames;
    const auto start = std::chrono::steady_clock::now();
    ssme::synthetic::GenerateDataset(config, out);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print(stderr, "ssme_synth: {} sequences x {} frames ({}) written to {} in {:.1f} s\n",
               config.num_sequences, config.num_frames, config.size, out, seconds);
    return 0;
  } catch (const ssme::UsageError& e) {
    fmt::print(stderr, "ssme_synth: {}\n", PrintableMessage(e.what()));
    return 2;
  } catch (const ssme::InputError& e) {
    fmt::print(stderr, "ssme_synth: {}\n", PrintableMessage(e.what()));
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "ssme_synth: internal error: {}\n", PrintableMessage(e.what()));
    return 1;
  }
}

}  // namespace ssme

int main(int argc, char** argv) { return ssme::RunSsmeSynth(argc, argv); }
