// The file-based entry points (docs/python.md): the adapters' ground truth and predictions as
// arrays (load_gt_arrays, load_prediction_arrays), the whole ssme_eval run (evaluate_run, through
// reports/evaluation.h: the same code as the program) and the reports' leaderboard and Table-2
// renderings of results (leaderboard_json, results_table, table_layout). Results cross as the JSON
// text of protocol 5.15, so Python sees exactly the results files' values.

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>

#include "adapters/ground_truth.h"
#include "adapters/prediction.h"
#include "benchmark/result_codec.h"
#include "core/error.h"
#include "io/output_set.h"
#include "python/src/bindings.h"
#include "reports/evaluation.h"
#include "reports/leaderboard.h"
#include "reports/results_file.h"
#include "reports/tables.h"

namespace ssme::python {

namespace {

using namespace pybind11::literals;

// A loaded ground truth, kept for load_prediction_arrays (the adapters match frames against it).
struct GtHandle {
  std::shared_ptr<const GtDataset> dataset;
};

// Frames 0..F-1 of `source` into a new (F, V, 3) float32 array (zeros for a missing frame) and
// their cameras (None for a missing one), loaded with the GIL released.
std::pair<py::array_t<float>, py::list> LoadAllFrames(const FrameSource& source,
                                                      size_t num_vertices) {
  const size_t frames = source.NumFrames();
  py::array_t<float> vertices(
      {static_cast<py::ssize_t>(frames), static_cast<py::ssize_t>(num_vertices), py::ssize_t{3}});
  float* out = vertices.mutable_data();
  std::vector<std::optional<Camera>> cameras(frames);
  {
    py::gil_scoped_release release;
    std::memset(out, 0, frames * num_vertices * 3 * sizeof(float));
    for (size_t t = 0; t < frames; ++t) {
      if (!source.HasFrame(t)) continue;
      const MeshFrame frame = source.LoadFrame(t);
      if (frame.vertices.size() != num_vertices) {
        throw InputError(fmt::format("frame {}: {} vertices, the topology has {}",
                                     source.FrameName(t), frame.vertices.size(), num_vertices));
      }
      for (size_t i = 0; i < num_vertices; ++i) {
        for (int c = 0; c < 3; ++c) out[(t * num_vertices + i) * 3 + c] = frame.vertices[i][c];
      }
      cameras[t] = frame.camera;
    }
  }
  py::list camera_list;
  for (const auto& camera : cameras) {
    camera_list.append(camera ? CameraToPython(*camera) : py::none());
  }
  return {vertices, camera_list};
}

py::dict LoadGtArrays(const std::string& dir, const py::handle& apply_head_pose,
                      const py::handle& sequence_ids) {
  GtOptions options;
  if (!apply_head_pose.is_none()) options.apply_head_pose = apply_head_pose.cast<bool>();
  std::shared_ptr<GtDataset> dataset;
  {
    py::gil_scoped_release release;
    dataset = std::make_shared<GtDataset>(LoadGroundTruth(dir, options));
  }
  std::vector<std::string> wanted;
  if (!sequence_ids.is_none()) wanted = sequence_ids.cast<std::vector<std::string>>();
  for (const std::string& id : wanted) {
    bool found = false;
    for (const GtSequence& sequence : dataset->sequences)
      found = found || sequence.definition.id == id;
    if (!found) {
      throw InputError(fmt::format("{}/benchmark.json: no sequence \"{}\"", dir, id));
    }
  }
  py::list sequences;
  for (size_t s = 0; s < dataset->sequences.size(); ++s) {
    const GtSequence& sequence = dataset->sequences[s];
    if (!sequence_ids.is_none() &&
        std::find(wanted.begin(), wanted.end(), sequence.definition.id) == wanted.end()) {
      continue;
    }
    auto [vertices, cameras] = LoadAllFrames(*sequence.source, dataset->topology.num_vertices);
    py::list gaps;
    for (const FrameGap& gap : sequence.spacing.gaps) {
      gaps.append(py::dict("from"_a = gap.from, "to"_a = gap.to, "step"_a = gap.step));
    }
    sequences.append(py::dict(
        "index"_a = s, "id"_a = sequence.definition.id, "subject"_a = sequence.definition.subject,
        "segment"_a = sequence.definition.segment, "camera_name"_a = sequence.definition.camera,
        "frames"_a = sequence.definition.frames,
        "camera"_a = PinholeCameraObject{sequence.camera, dataset->definition.width,
                                         dataset->definition.height},
        "vertices"_a = vertices, "triangles"_a = TrianglesToNumpy(sequence.source->Triangles()),
        "head_pose_applied"_a = sequence.head_pose_applied,
        "frame_step"_a = sequence.spacing.step ? py::object(py::int_(*sequence.spacing.step))
                                               : py::object(py::none()),
        "frame_gaps"_a = gaps));
  }
  return py::dict(
      "dir"_a = dataset->dir, "name"_a = dataset->definition.name,
      "image_size"_a = py::make_tuple(dataset->definition.width, dataset->definition.height),
      "topology"_a = dataset->topology, "sequences"_a = sequences, "handle"_a = GtHandle{dataset});
}

py::dict LoadPredictionArrays(const std::string& method_dir, const GtHandle& gt, bool smoothed,
                              bool strict, const py::handle& sequence_indices) {
  std::vector<MethodEntry> entries;
  {
    py::gil_scoped_release release;
    entries = LoadMethod(method_dir);
  }
  const MethodEntry* entry = nullptr;
  for (const MethodEntry& candidate : entries) {
    if ((candidate.method.temporal_sigma > 0) == smoothed) entry = &candidate;
  }
  if (entry == nullptr) {
    throw InputError(fmt::format(
        "{}/method.json: no smoothed entry (options.temporal_sigma is not set)", method_dir));
  }
  const GtDataset& dataset = *gt.dataset;
  std::vector<size_t> indices;
  if (sequence_indices.is_none()) {
    for (size_t s = 0; s < dataset.sequences.size(); ++s) indices.push_back(s);
  } else {
    indices = sequence_indices.cast<std::vector<size_t>>();
  }
  py::list sequences;
  for (size_t s : indices) {
    PredictionSequence prediction;
    {
      py::gil_scoped_release release;
      prediction = OpenPrediction(*entry, dataset, s, strict);
    }
    auto [vertices, cameras] = LoadAllFrames(*prediction.source, entry->topology.num_vertices);
    const std::vector<std::string>& names = dataset.sequences.at(s).definition.frames;
    py::list present, missing;
    for (size_t t = 0; t < names.size(); ++t) present.append(prediction.source->HasFrame(t));
    for (size_t t : prediction.missing_frames) missing.append(names.at(t));
    sequences.append(py::dict(
        "index"_a = s, "id"_a = dataset.sequences.at(s).definition.id, "vertices"_a = vertices,
        "triangles"_a = TrianglesToNumpy(prediction.source->Triangles()), "cameras"_a = cameras,
        "present"_a = present, "missing_frames"_a = missing,
        "unmatched_files"_a = prediction.unmatched_files, "warnings"_a = prediction.warnings));
  }
  const MethodInfo& method = entry->method;
  return py::dict("dir"_a = entry->dir, "name"_a = method.name, "category"_a = method.category,
                  "adapter"_a = method.adapter, "folder"_a = method.folder, "id"_a = method.id,
                  "temporal_sigma"_a = method.temporal_sigma, "topology"_a = entry->topology,
                  "sequences"_a = sequences);
}

py::dict EvaluateRun(const std::string& gt_dir, const std::string& pred_dir,
                     const std::string& out_dir, const EvalConfig& config, int threads,
                     const std::string& shard, bool quiet, bool table_intervals) {
  RunOptions options;
  options.gt_dir = gt_dir;
  options.pred_dir = pred_dir;
  options.out_dir = out_dir;
  options.config = config;
  options.threads = threads;
  options.quiet = quiet;
  ParseShard(shard, &options.shard_index, &options.shard_count);
  OutputOptions output_options;
  output_options.table_intervals = table_intervals;
  EvaluationRun run;
  std::vector<std::string> results_text;
  {
    py::gil_scoped_release release;
    run = RunEvaluation(options, output_options, std::cerr);
    for (const EntryResult& entry : run.results) {
      results_text.push_back(DumpJson(ResultsJson(entry), 1));
    }
  }
  return py::dict("results"_a = results_text, "result_files"_a = run.files.results,
                  "leaderboard"_a = run.files.leaderboard, "markdown"_a = run.files.markdown,
                  "latex"_a = run.files.latex, "html"_a = run.files.html,
                  "computed"_a = run.stats.computed, "cached"_a = run.stats.cached);
}

// Results files' texts (protocol 5.15) as EntryResults, named results[i] in messages.
std::vector<EntryResult> ParseResultsTexts(const std::vector<std::string>& texts) {
  std::vector<EntryResult> results;
  for (size_t i = 0; i < texts.size(); ++i) {
    const std::string where = fmt::format("results[{}]", i);
    ordered_json json;
    try {
      json = ordered_json::parse(texts[i]);
    } catch (const nlohmann::json::parse_error& e) {
      throw InputError(fmt::format("{}: not valid JSON: {}", where, e.what()));
    }
    results.push_back(ParseResultsJson(json, where));
  }
  if (results.empty()) throw InputError("no results given");
  return results;
}

std::string LeaderboardText(const std::vector<std::string>& texts) {
  const std::vector<EntryResult> results = ParseResultsTexts(texts);
  return DumpJson(LeaderboardJson(BuildLeaderboard(results)), 1);
}

std::string ResultsTable(const std::vector<std::string>& texts, bool latex, bool intervals) {
  const std::vector<EntryResult> results = ParseResultsTexts(texts);
  const Leaderboard board = BuildLeaderboard(results);
  const TableOptions options{intervals};
  return latex ? LatexTable(board, options) : MarkdownTable(board, options);
}

py::dict TableLayoutOf(const std::vector<std::string>& texts) {
  const std::vector<EntryResult> results = ParseResultsTexts(texts);
  const TableLayout layout = BuildTableLayout(BuildLeaderboard(results));
  py::list columns, rows;
  for (const TableLayout::Column& column : layout.columns) {
    columns.append(py::dict("category"_a = column.category,
                            "category_title"_a = CategoryTitle(column.category),
                            "metric"_a = column.is_cd ? "cd" : "ssme", "region"_a = column.region));
  }
  for (const TableLayout::Row& row : layout.rows) {
    rows.append(py::dict("method"_a = row.method, "cells"_a = row.cells, "best"_a = row.best,
                         "partial"_a = row.partial, "intervals"_a = row.intervals));
  }
  return py::dict("columns"_a = columns, "rows"_a = rows, "partial_note"_a = kPartialNote);
}

// The results/*.json members of out_dir's current output set; InputError when it has none.
std::vector<std::string> OutputSetResults(const std::string& out_dir) {
  const auto set = ReadOutputSet(out_dir);
  if (!set) {
    throw InputError(fmt::format(
        "{}: holds no complete output set ({} is missing: not an ssme_eval output folder, or its "
        "last run failed, was stopped or is still running)",
        out_dir, kOutputSetFile));
  }
  std::vector<std::string> files;
  for (const OutputSetFile& file : *set) {
    if (file.path.starts_with("results/") && file.path.ends_with(".json")) {
      files.push_back((std::filesystem::path(out_dir) / file.path).string());
    }
  }
  return files;
}

}  // namespace

void BindData(py::module_& m) {
  py::class_<GtHandle>(m, "_GtHandle");
  m.def("load_gt_arrays", &LoadGtArrays, "dir"_a, "apply_head_pose"_a, "sequences"_a,
        "The GT tree through adapters/ground_truth.h; called by ssme.load_gt.");
  m.def("load_prediction_arrays", &LoadPredictionArrays, "method_dir"_a, "gt"_a, "smoothed"_a,
        "strict"_a, "sequences"_a,
        "A method folder through adapters/prediction.h; called by ssme.load_prediction.");

  py::class_<EvalConfig>(m, "_EvalConfig")
      .def(py::init<>())
      .def_readwrite("windows", &EvalConfig::num_windows)
      .def_readwrite("stride", &EvalConfig::stride)
      .def_readwrite("min_coverage", &EvalConfig::min_coverage)
      .def_readwrite("cd_alignment", &EvalConfig::cd_alignment)
      .def_readwrite("cd_every", &EvalConfig::cd_every)
      .def_readwrite("strict", &EvalConfig::strict)
      .def_readwrite("heatmap_frames", &EvalConfig::heatmap_frames)
      .def_readwrite("heatmap_max", &EvalConfig::heatmap_max);
  m.def("evaluate_run", &EvaluateRun, "gt_dir"_a, "pred_dir"_a, "out_dir"_a, "config"_a,
        "threads"_a, "shard"_a, "quiet"_a, "table_intervals"_a,
        "The ssme_eval run (reports/evaluation.h); called by ssme.evaluate.");
  m.def("check_current_output", &CheckCurrentOutput, "file"_a,
        "InputError unless the file is a member of its output folder's current output set "
        "(protocol 6.6).");
  m.def("output_set_results", &OutputSetResults, "out_dir"_a,
        "The results files of an output folder's current set (protocol 6.6).");
  m.def("leaderboard_json", &LeaderboardText, "results"_a,
        "leaderboard.json (protocol 5.16) of results texts.");
  m.def("results_table", &ResultsTable, "results"_a, "latex"_a, "intervals"_a,
        "leaderboard.md / leaderboard.tex (protocol 5.18) of results texts.");
  m.def("table_layout", &TableLayoutOf, "results"_a,
        "The cells of Table 2 (reports/tables.h) of results texts.");
}

}  // namespace ssme::python
