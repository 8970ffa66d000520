#pragma once

// Aggregation over sequences (protocol 4). Per region r:
//   SSME_h(r)   = mean over the sequences s where SSME_h(s, r) is defined;
//   SSME-bar(r) = mean over h = 1..N_H of the defined SSME_h(r) (protocol 2.7: windows without a
//   value
//                 are left out and counted in windows_used);
//   CD mean / median / std = means over the sequences with CD of the per-sequence statistics;
//   coverage    = mean over all sequences of the per-sequence coverage.
// Each sequence weighs the same, whatever its length. Sums run in sequence order, so the result
// depends only on the inputs, not on how they were computed (threads, shards, cache).

#include <string>
#include <vector>

#include "benchmark/results.h"

namespace ssme {

// `sequences[s].regions` must follow `region_names`, each with `num_windows` SSME_h values;
// std::invalid_argument otherwise. A region nulled everywhere gets the reason its sequences share,
// or a generic one when they differ.
std::vector<RegionResult> AggregateSequences(const std::vector<SequenceResult>& sequences,
                                             const std::vector<std::string>& region_names,
                                             int num_windows);

}  // namespace ssme
