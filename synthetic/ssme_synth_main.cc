// ssme_synth --size demo|full|tiny --out DIR [--seed N] [--sequences N] [--frames N]
// ssme_synth --write-topologies DIR
// Generates the synthetic Multiface-style subset (synthetic/README.md). Exit codes as ssme_eval:
// 0 success, 2 usage error, 3 invalid input (an unwritable file), 1 internal error.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exception>

#include "core/error.h"
#include "synthetic/generator.h"

int main(int argc, char** argv) {
  CLI::App app{"Generates the synthetic Multiface-style benchmark subset"};
  std::string size = "demo", out, topologies_dir;
  uint64_t seed = 1;
  int sequences = 0, frames = 0;
  app.add_option("--size", size, "demo | full | tiny")
      ->check(CLI::IsMember({"demo", "full", "tiny"}));
  app.add_option("--out", out, "output folder (gets gt/ and pred/)");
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
    fmt::print(stderr, "ssme_synth: {}\n", e.what());
    return 2;
  } catch (const ssme::InputError& e) {
    fmt::print(stderr, "ssme_synth: {}\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "ssme_synth: internal error: {}\n", e.what());
    return 1;
  }
}
