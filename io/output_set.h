#pragma once

// Output sets and the one-writer rule of an output folder (protocol 6.6, 6.7).
//
// An output set is the group of files one run, merge or leaderboard rebuild publishes into --out
// (results, error maps, leaderboard files, report and figures). The files are staged in
// <out>/.staging/ first, so a run that fails while it renders (disk full, a kill, an input error)
// leaves the previous set untouched. Publishing then runs these steps in order:
//   1. remove <out>/output_set.json: from here on the folder holds no complete set;
//   2. rename each staged file into place (same file system, so each rename is atomic);
//   3. delete the files of the previous set, and any other file in the set's own folders, that
//      the new set does not have (results of a method removed since, maps of a dropped frame);
//   4. write <out>/output_set.json ("ssme-output-set/1": every file of the set with its size).
// A kill at any point leaves either the previous complete set (before 1) or a folder without
// output_set.json, which every reader of outputs refuses (CheckCurrentOutput). Readers therefore
// see the files of exactly one completed run, never a mixture, and never a stale file.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ssme {

inline constexpr const char* kOutputSetFile = "output_set.json";
inline constexpr const char* kOutputSetSchema = "ssme-output-set/1";

// Holds the write lock of an output folder while it lives (protocol 6.7): an fcntl record lock on
// <out>/.ssme_eval.lock, released by the kernel when the process ends however it ends. Creates
// the folder. UsageError (exit 2) when another process, or another lock object in this process,
// holds it, naming the folder and the other process; also when the folder cannot be created.
// On a file system without record locks the lock is skipped with a warning on `warnings`.
class OutputFolderLock {
 public:
  explicit OutputFolderLock(const std::string& out_dir, std::string* warnings = nullptr);
  ~OutputFolderLock();
  OutputFolderLock(const OutputFolderLock&) = delete;
  OutputFolderLock& operator=(const OutputFolderLock&) = delete;

 private:
  int fd_ = -1;
  std::string key_;
};

struct OutputSetFile {
  std::string path;  // relative to the output folder, '/'-separated
  uint64_t bytes = 0;
};

// The current set of `out_dir` (sorted by path), or nullopt when it has no output_set.json.
// InputError if the file exists but is not a valid ssme-output-set/1 file.
std::optional<std::vector<OutputSetFile>> ReadOutputSet(const std::string& out_dir);

// Stages the files of a new output set and publishes them as described above.
class OutputSetWriter {
 public:
  // `swept`: the places of the set, relative to the output folder: a folder (ending in '/', e.g.
  // "results/") whose files not in the new set are deleted at publishing, or a file of the set
  // ("leaderboard.json") deleted when the new set lacks it; `keep`: files of the previous set that
  // stay members without being staged again (a leaderboard rebuild keeps the results it read).
  // Removes a staging folder left by a killed run.
  OutputSetWriter(std::string out_dir, std::vector<std::string> swept,
                  std::function<bool(const std::string&)> keep = {});
  ~OutputSetWriter();  // removes the staging folder unless published
  OutputSetWriter(const OutputSetWriter&) = delete;
  OutputSetWriter& operator=(const OutputSetWriter&) = delete;

  // Writes `bytes` as the staged copy of <out>/<relative>; returns the path it will have.
  std::string Stage(const std::string& relative, std::string_view bytes);
  // Steps 1-4. UsageError if a rename or delete fails (the folder then holds no complete set).
  void Publish();

 private:
  std::string out_dir_;
  std::vector<std::string> swept_;
  std::function<bool(const std::string&)> keep_;
  std::vector<OutputSetFile> staged_;
  bool published_ = false;
};

// InputError unless `file` (a results file or a leaderboard.json) may be read as a current
// output: when it lies in an output folder (its folder, or the folder above results/, has
// output_set.json, cache/manifest.json or leaderboard.json), that folder's output_set.json must
// exist and list it with its present size. A file outside any output folder (results collected
// by hand) passes.
void CheckCurrentOutput(const std::string& file);

}  // namespace ssme
