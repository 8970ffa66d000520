// End-to-end tests of the ssme_eval tools around an evaluation: `check` (every problem of a
// prediction tree at once), `init` (a method.json and the folders an adapter reads), the
// --sequences / --methods selections, the refusal of empty and unreadable inputs, the table of
// numbers after a run, the leaderboard's "not comparable" message, `compare` of two runs and the
// --export-maps / --export-cd-ply files. Analytic answers come from the plane tree of
// cli_fixture.h: the "double" prediction has SSME_h = 0.1 h px, the "exact" one 0.

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/video.hpp>

#include "cli_fixture.h"

using namespace e2e;

namespace {

const fs::path kTinyGt = fs::path(SSME_E2E_DATA) / "gt";
const fs::path kTinyPred = fs::path(SSME_E2E_DATA) / "pred";

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The plane tree with a second sequence "s2", a copy of "s1" (same subject, segment and camera),
// predicted by both methods.
fs::path MakeTwoSequencePlaneTree(const std::string& name) {
  const fs::path root = MakePlaneTree(name);
  json benchmark = ReadJson(root / "gt" / "benchmark.json");
  json second = benchmark["sequences"][0];
  second["id"] = "s2";
  benchmark["sequences"].push_back(second);
  WriteText(root / "gt" / "benchmark.json", benchmark.dump(1));
  for (const char* method : {"double", "exact"}) {
    fs::copy(root / "pred" / method / "s1", root / "pred" / method / "s2",
             fs::copy_options::recursive);
  }
  return root;
}

std::string PlaneArgs(const fs::path& root, const std::string& pred = "pred") {
  return fmt::format("--gt {} --pred {} --windows 3 --cd-every 0", (root / "gt").string(),
                     (root / pred).string());
}

// The vertices of a binary PLY written by WriteErrorPly: position and the "error" property.
struct ErrorPlyVertex {
  float x, y, z, error;
};
std::vector<ErrorPlyVertex> ReadErrorPly(const fs::path& path) {
  const std::string bytes = ReadFileToString(path.string());
  const size_t end = bytes.find("end_header\n");
  REQUIRE(end != std::string::npos);
  const std::string header = bytes.substr(0, end);
  REQUIRE(Contains(header, "property float error"));
  const size_t count_at = header.find("element vertex ") + std::strlen("element vertex ");
  const size_t count = std::stoul(header.substr(count_at));
  std::vector<ErrorPlyVertex> vertices(count);
  const char* data = bytes.data() + end + std::strlen("end_header\n");
  for (size_t i = 0; i < count; ++i) {
    std::memcpy(&vertices[i], data + i * 19, 4 * sizeof(float));  // x y z error, then r g b
  }
  return vertices;
}

}  // namespace

TEST_CASE("check: every problem of a prediction tree at once, exit 3; a clean tree exits 0") {
  const fs::path root = kWork / "check";
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path pred = root / "pred";
  fs::copy(kTinyPred, pred, fs::copy_options::recursive);
  const std::string seq1 = "synth001--E001_jaw_open--400002", seq2 = "synth001--E002_smile--400009";
  // method.json with a misspelt and missing fields.
  WriteText(pred / "flowface_like" / "method.json",
            R"({"adaptor": "perspective", "topology": "synthetic_flame_like"})");
  // A sequence folder named after the segment.
  fs::rename(pred / "3ddfa_like" / seq2, pred / "3ddfa_like" / "E002_smile");
  // A missing frame and a truncated mesh.
  fs::remove(pred / "deca_like" / seq1 / "meshes" / "000103.obj");
  WriteText(pred / "deca_like" / seq1 / "meshes" / "000104.obj", "v 1 2\n");
  // The wrong topology: 468-vertex meshes against a 5576-vertex descriptor.
  json hrn = ReadJson(pred / "hrn_like" / "method.json");
  hrn["topology"] = "synthetic_flame_like";
  WriteText(pred / "hrn_like" / "method.json", hrn.dump(1));
  // A side-file entry missing for a present mesh.
  const fs::path tracker = pred / "mpt_like" / seq1 / "tracker.json";
  json mpt = ReadJson(tracker);
  mpt["frames"].erase("000105");
  WriteText(tracker, mpt.dump(1));
  // A method folder without method.json, and a folder that is no method.
  fs::create_directories(pred / "no_method");
  fs::copy(kTinyPred / "prnet_like" / seq2, pred / "no_method" / seq2, fs::copy_options::recursive);
  fs::create_directories(pred / "docs");

  const std::string args = fmt::format("check --gt {} --pred {}", kTinyGt.string(), pred.string());
  const RunResult run = Run(args);
  INFO(run.out);
  INFO(run.err);
  CHECK(run.code == 3);
  CHECK(run.err ==
        "ssme_eval: invalid input: " + pred.string() + ": 12 problems (listed on stdout)\n");
  const std::string& out = run.out;
  const std::string flowface = (pred / "flowface_like" / "method.json").string();
  CHECK(Contains(out, flowface + ": unknown field \"adaptor\" (did you mean \"adapter\"?"));
  CHECK(Contains(out, flowface + ": missing \"name\": the method's name in the leaderboard"));
  CHECK(Contains(out, flowface + ": missing \"adapter\": one of perspective, screen, ortho_crop, "
                                 "mpt, hrn"));
  CHECK(Contains(out, flowface + ": missing \"category\": \"single-image\""));
  CHECK(Contains(out, (pred / "3ddfa_like" / "E002_smile").string() +
                          ": matches no GT sequence (closest GT id: \"" + seq2 + "\")"));
  CHECK(Contains(out, (pred / "3ddfa_like" / seq2).string() +
                          ": no such folder: none of the 12 GT frames has a mesh"));
  CHECK(Contains(out, (pred / "deca_like" / seq1).string() + ": 1 of 12 frames missing: 000103"));
  // The tiny deca_like lacks the frames 000110 .. 000118 of its second sequence by design.
  CHECK(Contains(out, (pred / "deca_like" / seq2).string() +
                          ": 9 of 12 frames missing: 000110 .. 000118 (9)"));
  CHECK(Contains(out, (pred / "deca_like" / seq1 / "meshes" / "000104.obj").string() + ":1: "));
  CHECK(Contains(
      out, (pred / "hrn_like" / "method.json").string() + ": 24 meshes of 468 vertices (e.g. "));
  CHECK(Contains(out, "but the topology \"synthetic_flame_like\" has 5576"));
  CHECK(Contains(out, "ssme_topology transfer --mesh "));
  CHECK(Contains(out, (pred / "mpt_like" / seq1 / "meshes" / "000105.ply").string() +
                          ": frame 000105 has no camera in " + tracker.string()));
  CHECK(Contains(out, (pred / "no_method").string() +
                          ": has sequence folders with meshes/ but no method.json"));
  CHECK(Contains(out, "ignored (no method.json, no sequence folders): docs\n"));
  CHECK(Contains(out,
                 "prnet_like \"PRNet-like\" [single-image, adapter screen]: ok (2 "
                 "sequences, 24/24 frames matched)\n"));
  CHECK(Contains(out, "12 problems in 5 of 6 methods and 1 other folder\n"));

  // --methods and --sequences narrow the check; --allow-missing turns missing frames into
  // warnings, so the untouched prnet_like and the sequence of deca_like with only its missing
  // frame are clean.
  const RunResult clean = Run(args + " --methods prnet_like");
  CHECK(clean.code == 0);
  CHECK(Contains(clean.out, "1 methods checked: no problems\n"));
  const RunResult missing_only =
      Run(args + " --methods deca_like --sequences '*smile*' --allow-missing");
  INFO(missing_only.out);
  CHECK(missing_only.code == 0);
  CHECK(Contains(missing_only.out, "  warning: " + (pred / "deca_like" / seq2).string() +
                                       ": 9 of 12 frames missing"));
  CHECK(Run(args + " --methods nothing_like_this").code == 2);
  CHECK(Run(args + " --sequences nothing_like_this").code == 2);
  CHECK(Run(fmt::format("check --gt {}/nowhere --pred {}", kTinyGt.string(), pred.string())).code ==
        3);
}

TEST_CASE("init: a valid method.json and the sequence folders; the filled tree checks clean") {
  const fs::path root = MakePlaneTree("init");
  const fs::path method = root / "pred" / "mine";
  const std::string gt = (root / "gt").string();
  // A topology file inside the method folder is written relative to it.
  WriteText(method / "plane.json", PlaneTopology());
  const std::string init = fmt::format("init {} --gt {}", method.string(), gt);
  // screen needs y_flip and depth: both named, nothing written.
  const RunResult screen =
      Run(init + " --adapter screen --category single-image --topology synthetic_gt");
  CHECK(screen.code == 2);
  CHECK(Contains(screen.err, "needs options.y_flip (one of: none, H, H-1)"));
  CHECK(Contains(screen.err, "needs options.depth (one of: larger-is-closer, smaller-is-closer)"));
  CHECK_FALSE(fs::exists(method / "method.json"));
  CHECK(Run(init + " --adapter deca --category sequence --topology synthetic_gt").code == 2);
  CHECK(Run(init + " --adapter perspective --category video --topology synthetic_gt").code == 2);
  CHECK(Run(init + " --adapter perspective --category sequence --topology no_such").code == 2);

  const RunResult made = Run(init + " --adapter perspective --category sequence --topology " +
                             (method / "plane.json").string() + " --name Mine");
  INFO(made.err);
  REQUIRE(made.code == 0);
  CHECK(ReadJson(method / "method.json") == json({{"name", "Mine"},
                                                  {"adapter", "perspective"},
                                                  {"topology", "plane.json"},
                                                  {"category", "sequence"},
                                                  {"options", json::object()}}));
  CHECK(fs::is_directory(method / "s1" / "meshes"));
  CHECK(Contains(made.err, (method / "s1").string() +
                               "/meshes/<frame>.obj or .ply for its 8 frames (000000 .. 000007), "
                               "and " +
                               (method / "s1").string() + "/cameras.json"));
  // An existing method.json needs --force.
  CHECK(Run(init + " --adapter perspective --category sequence --topology synthetic_gt").code == 2);

  // The empty skeleton: every frame missing; filled with the exact prediction: clean, and the
  // evaluation gives the exact prediction's numbers.
  const RunResult empty = Run(fmt::format("check --gt {} --pred {}", gt, method.string()));
  CHECK(empty.code == 3);
  CHECK(Contains(empty.out, (method / "s1").string() + ": 0 frames matched: none of the 8 GT "
                                                       "frames has a mesh"));
  for (const auto& item : fs::directory_iterator(root / "pred" / "exact" / "s1" / "meshes")) {
    fs::copy(item.path(), method / "s1" / "meshes" / item.path().filename());
  }
  fs::copy(root / "pred" / "exact" / "s1" / "cameras.json", method / "s1" / "cameras.json");
  const RunResult filled = Run(fmt::format("check --gt {} --pred {}", gt, method.string()));
  INFO(filled.out);
  CHECK(filled.code == 0);
  CHECK(Contains(filled.out,
                 "mine \"Mine\" [sequence, adapter perspective]: ok (1 sequences, "
                 "8/8 frames matched)"));
  const fs::path out = root / "out";
  REQUIRE(Run(PlaneArgs(root) + " --quiet --out " + out.string()).code == 0);
  const json mine = ReadJson(out / "results" / "mine.json");
  CHECK(mine["method"]["name"] == "Mine");
  CHECK(mine["summary"] == ReadJson(out / "results" / "exact.json")["summary"]);
}

TEST_CASE("No silent empties: stray folders and sequences without frames are input errors") {
  const fs::path root = MakePlaneTree("empties");
  const fs::path out = root / "out";
  // The double prediction's folder named after the segment ("seg") instead of the id ("s1").
  fs::rename(root / "pred" / "double" / "s1", root / "pred" / "double" / "seg");
  const RunResult run = Run(PlaneArgs(root) + " --out " + out.string());
  CHECK(run.code == 3);
  const fs::path double_dir = root / "pred" / "double";
  CHECK(run.err == fmt::format("ssme_eval: invalid input: {}/seg: matches no GT sequence (closest "
                               "GT id: \"s1\"); {}/s1: no such folder, so none of the 8 frames of "
                               "GT sequence \"s1\" is predicted (closest folder there: \"seg\") "
                               "(--allow-missing evaluates them anyway)\n",
                               double_dir.string(), double_dir.string()));
  CHECK_FALSE(fs::exists(out / "results"));
  // --allow-missing: warnings in the plan, the sequence evaluated with every frame missing.
  const RunResult allowed = Run(PlaneArgs(root) + " --allow-missing --out " + out.string());
  INFO(allowed.err);
  REQUIRE(allowed.code == 0);
  CHECK(Contains(allowed.err, "warning: " + double_dir.string() + "/seg: matches no GT sequence"));
  const json result = ReadJson(out / "results" / "double.json");
  CHECK(result["sequences"][0]["missing_frames"].size() == kPlaneFrames);
  CHECK(result["summary"]["face"]["ssme"].is_null());
  fs::rename(double_dir / "seg", double_dir / "s1");

  // A folder whose meshes are named otherwise: 0 of 8 frames matched, the files named.
  for (int t = 0; t < kPlaneFrames; ++t) {
    const fs::path mesh = double_dir / "s1" / "meshes" / fmt::format("{:06d}.obj", t);
    fs::rename(mesh, double_dir / "s1" / "meshes" / fmt::format("frame{}.obj", t));
  }
  const RunResult renamed = Run(PlaneArgs(root) + " --quiet --out " + out.string());
  CHECK(renamed.code == 3);
  CHECK(Contains(renamed.err, (double_dir / "s1").string() +
                                  ": 0 of 8 frames matched: no meshes/<frame>.obj or .ply named "
                                  "after a GT frame (000000 ... 000007); meshes/ holds 8 files "
                                  "named otherwise, e.g. frame0.obj"));

  // --windows beyond the sequence's 8 frames: a warning in the plan.
  const RunResult windows = Run(fmt::format(
      "--gt {} --pred {} --windows 10 --cd-every 0 --out {} "
      "--methods exact",
      (root / "gt").string(), (root / "pred").string(), (root / "out_windows").string()));
  CHECK(windows.code == 0);
  CHECK(Contains(windows.err,
                 "warning: --windows 10: sequence \"s1\" has 8 frames, so its "
                 "windows stop at h = 7"));
}

TEST_CASE("No silent loss: loops, files and unreadable folders are input errors naming them") {
  const fs::path root = MakePlaneTree("loss");
  const fs::path out = root / "out";
  const fs::path seq = root / "pred" / "double" / "s1";
  auto run = [&] { return Run(PlaneArgs(root) + " --quiet --out " + out.string()); };
  auto expect = [&](const RunResult& result, const std::string& message) {
    INFO(result.err);
    CHECK(result.code == 3);
    CHECK(result.err == "ssme_eval: invalid input: " + message + "\n");
    CHECK_FALSE(fs::exists(out / "leaderboard.json"));
  };
  fs::rename(seq, root / "s1.real");
  fs::create_symlink("s1", seq);  // a sequence folder that is a symbolic-link loop
  expect(run(), seq.string() + ": a symbolic-link loop");
  fs::remove(seq);
  WriteText(seq, "not a folder\n");  // a sequence "folder" that is a file
  expect(run(), seq.string() + ": a regular file, not a folder (expected a sequence folder)");
  fs::remove(seq);
  fs::rename(root / "s1.real", seq);
  fs::rename(seq / "meshes", root / "meshes.real");
  fs::create_symlink("meshes", seq / "meshes");
  expect(run(), (seq / "meshes").string() +
                    ": a symbolic-link loop (expected the meshes/ folder of a sequence)");
  fs::remove(seq / "meshes");
  WriteText(seq / "meshes", "not a folder\n");
  expect(run(), (seq / "meshes").string() +
                    ": a regular file, not a folder (expected the meshes/ folder of a sequence)");
  fs::remove(seq / "meshes");
  fs::rename(root / "meshes.real", seq / "meshes");
  // A method folder that loops, a link to nothing, a method.json that is a folder.
  fs::create_symlink("loop", root / "pred" / "loop");
  expect(run(), (root / "pred" / "loop").string() + ": a symbolic-link loop");
  fs::remove(root / "pred" / "loop");
  fs::create_symlink("nowhere", root / "pred" / "gone");
  expect(run(), (root / "pred" / "gone").string() + ": a dangling symbolic link");
  fs::remove(root / "pred" / "gone");
  fs::create_directories(root / "pred" / "odd" / "method.json");
  expect(run(), (root / "pred" / "odd" / "method.json").string() + ": not a regular file");
  fs::remove_all(root / "pred" / "odd");
  REQUIRE(run().code == 0);

  // A folder laid out like a method but without method.json is named even with --quiet.
  fs::copy(root / "pred" / "exact", root / "pred" / "forgotten", fs::copy_options::recursive);
  fs::remove(root / "pred" / "forgotten" / "method.json");
  const RunResult quiet = run();
  CHECK(quiet.code == 0);
  CHECK(quiet.err == fmt::format("warning: {} has sequence folders with meshes/ but no "
                                 "method.json: ignored (ssme_eval init {} --gt GT --adapter A "
                                 "--category C --topology T writes one)\n",
                                 (root / "pred" / "forgotten").string(),
                                 (root / "pred" / "forgotten").string()));
  fs::remove_all(root / "pred" / "forgotten");

  // Unreadable folders. As root, permissions do not stop a read, so the run drops to the user
  // nobody (setpriv); without setpriv as root the sub-case cannot be made and is skipped.
  std::string prefix;
  if (::geteuid() == 0) {
    if (std::system("command -v setpriv > /dev/null 2>&1") != 0) {
      WARN("skipped: unreadable folders (running as root, and no setpriv to drop privileges)");
      return;
    }
    prefix = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
  }
  const fs::path open_out = root / "out_nobody";
  fs::create_directories(open_out);
  fs::permissions(open_out, fs::perms::all);
  const std::string command = fmt::format("{}{} {} --quiet --out {}/o", prefix, SSME_EVAL_EXE,
                                          PlaneArgs(root), open_out.string());
  auto run_unprivileged = [&](const fs::path& locked) {
    fs::permissions(locked, fs::perms::none);
    const fs::path err = kWork / "unreadable_stderr.txt";
    const int status = std::system((command + " 2> " + err.string()).c_str());
    fs::permissions(locked, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                fs::perms::others_read | fs::perms::others_exec);
    RunResult result;
    result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.err = ReadFileToString(err.string());
    return result;
  };
  const RunResult method = run_unprivileged(root / "pred" / "double");
  CHECK(method.code == 3);
  CHECK(method.err == "ssme_eval: invalid input: " + (root / "pred" / "double").string() +
                          ": unreadable (Permission denied) (expected a method folder)\n");
  const RunResult sequence = run_unprivileged(seq);
  CHECK(sequence.code == 3);
  CHECK(sequence.err == "ssme_eval: invalid input: " + seq.string() +
                            ": unreadable (Permission denied) (expected a sequence folder)\n");
  const RunResult meshes = run_unprivileged(seq / "meshes");
  CHECK(meshes.code == 3);
  CHECK(meshes.err == "ssme_eval: invalid input: " + (seq / "meshes").string() +
                          ": unreadable (Permission denied) (expected the meshes/ folder of a "
                          "sequence)\n");
  fs::create_directories(root / "spare");
  CHECK(run_unprivileged(root / "spare").code == 0);  // nothing the run reads locked: it runs
}

TEST_CASE("--sequences and --methods: a selection, its numbers those of the full run") {
  const fs::path root = MakeTwoSequencePlaneTree("select");
  const fs::path full = root / "full", chosen = root / "chosen";
  REQUIRE(Run(PlaneArgs(root) + " --quiet --out " + full.string()).code == 0);
  const RunResult run =
      Run(PlaneArgs(root) + " --sequences 's2*' --methods 'dou*' --out " + chosen.string());
  INFO(run.err);
  REQUIRE(run.code == 0);
  CHECK(Contains(run.err, "Ground truth \"plane\": 1 sequences, 8 frames"));
  CHECK(fs::exists(chosen / "results" / "double.json"));
  CHECK_FALSE(fs::exists(chosen / "results" / "exact.json"));
  const json selected = ReadJson(chosen / "results" / "double.json");
  CHECK(selected["config"]["sequence_filter"] == json::array({"s2*"}));
  REQUIRE(selected["sequences"].size() == 1);
  const json whole = ReadJson(full / "results" / "double.json");
  CHECK_FALSE(whole["config"].contains("sequence_filter"));
  CHECK(selected["sequences"][0] == whole["sequences"][1]);
  CHECK(selected["summary"]["face"]["ssme"].get<double>() == Approx(0.2).epsilon(1e-4));
  // A selection reuses the full run's cache records (the key does not hold the selection).
  fs::copy(full, root / "again", fs::copy_options::recursive);
  const RunResult again =
      Run(PlaneArgs(root) + " --sequences s2 --out " + (root / "again").string());
  CHECK(Contains(again.err, "0 pairs evaluated, 2 taken from the cache"));
  // Repeatable; patterns that match nothing are usage errors.
  const RunResult both =
      Run(PlaneArgs(root) + " --quiet --sequences s1 --sequences s2 --out " + chosen.string());
  CHECK(both.code == 0);
  CHECK(ReadJson(chosen / "results" / "exact.json")["config"]["sequence_filter"] ==
        json::array({"s1", "s2"}));
  const RunResult no_sequence = Run(PlaneArgs(root) + " --sequences s9 --out " + chosen.string());
  CHECK(no_sequence.code == 2);
  CHECK(
      Contains(no_sequence.err, "--sequences \"s9\" matches none of the GT sequence ids (s1, s2)"));
  CHECK(Run(PlaneArgs(root) + " --methods x --out " + chosen.string()).code == 2);
  // Results of another selection do not rank together, and the message says why.
  const RunResult mixed = Run(fmt::format(
      "leaderboard {} {} --out {}", (full / "results" / "exact.json").string(),
      (root / "chosen" / "results" / "double.json").string(), (root / "mixed").string()));
  CHECK(mixed.code == 3);
  CHECK(Contains(mixed.err, "sequence_filter is [] in " +
                                (full / "results" / "exact.json").string() + " but [s1, s2] in "));
}

TEST_CASE("A run prints its numbers; leaderboard names what is not comparable") {
  const fs::path root = MakePlaneTree("numbers");
  const fs::path a = root / "a", b = root / "b";
  const RunResult run = Run(PlaneArgs(root) + " --out " + a.string());
  INFO(run.err);
  REQUIRE(run.code == 0);
  // After the files: one line per entry, the exact prediction first (0), the double one at
  // 0.1 (N_H + 1) / 2 = 0.2 px; CD off; coverage 1 and just below 1.
  const size_t table = run.err.find(
      "\nentry   category  rank  SSME face px  CD face mm  cov face  "
      "missing\n");
  REQUIRE(table != std::string::npos);
  CHECK(Contains(run.err.substr(table),
                 "\nexact   sequence     1         0.000           -     "
                 "1.000        0\n"));
  CHECK(Contains(run.err.substr(table), "\ndouble  sequence     2         0.200           -"));
  CHECK(Run(PlaneArgs(root) + " --quiet --out " + a.string()).err.empty());

  // leaderboard and merge print the table too.
  const RunResult board = Run(fmt::format("leaderboard {}/results/exact.json --out {}", a.string(),
                                          (root / "board").string()));
  CHECK(Contains(board.err, "\nexact  sequence     1         0.000"));

  // Two runs of other CD options: refused, naming the option, both values and both files.
  REQUIRE(Run(fmt::format("--gt {} --pred {} --windows 3 --cd-every 2 --stride 2 --quiet --out {}",
                          (root / "gt").string(), (root / "pred").string(), b.string()))
              .code == 0);
  const std::string file_a = (a / "results" / "exact.json").string();
  const std::string file_b = (b / "results" / "double.json").string();
  const RunResult refused =
      Run(fmt::format("leaderboard {} {} --out {}", file_a, file_b, (root / "refused").string()));
  CHECK(refused.code == 3);
  CHECK(refused.err == fmt::format("ssme_eval: invalid input: results of \"exact\" and \"double\" "
                                   "are not comparable (protocol 5.16: they must share the "
                                   "benchmark, the regions and the options that change numbers): "
                                   "stride is 1 in {} but 2 in {}; cd_every is 0 in {} but 2 in "
                                   "{}\n",
                                   file_a, file_b, file_a, file_b));
}

TEST_CASE("compare RUN_A RUN_B: the runs entry by entry, as a table, JSON and Markdown") {
  const fs::path root = MakePlaneTree("compare_runs");
  const fs::path a = root / "a", b = root / "b";
  REQUIRE(Run(PlaneArgs(root) + " --quiet --out " + a.string()).code == 0);
  // Run B: N_H = 4, so the double prediction's SSME-bar is 0.25 instead of 0.2.
  REQUIRE(Run(fmt::format("--gt {} --pred {} --windows 4 --cd-every 0 --quiet --out {}",
                          (root / "gt").string(), (root / "pred").string(), b.string()))
              .code == 0);
  const fs::path json_path = root / "runs.json", markdown_path = root / "runs.md";
  const RunResult run = Run(fmt::format("compare {} {} --out {} --markdown {}", a.string(),
                                        b.string(), json_path.string(), markdown_path.string()));
  INFO(run.err);
  REQUIRE(run.code == 0);
  CHECK(Contains(run.out, "Differences of the runs:\n  windows: 3 (A) vs 4 (B)\n"));
  CHECK(Contains(run.out, "\ndouble  face       0.200     0.250    -0.050"));
  CHECK(Contains(run.out, "\nexact   face       0.000     0.000  "));
  const json comparison = ReadJson(json_path);
  CHECK(comparison["schema"] == "ssme-run-comparison/1");
  CHECK(comparison["a"]["config"]["windows"] == 3);
  CHECK(comparison["b"]["config"]["windows"] == 4);
  REQUIRE(comparison["entries"].size() == 2);
  const json& face = comparison["entries"][0]["regions"]["face"];  // A's leaderboard order
  CHECK(comparison["entries"][0]["id"] == "exact");
  CHECK(comparison["entries"][1]["regions"]["face"]["ssme"]["difference"].get<double>() ==
        Approx(-0.05).margin(1e-5));
  CHECK(face["ssme_h"]["difference"].size() == 3);  // h = 1..3, the smaller N_H
  CHECK(face["cd"]["a"].is_null());
  CHECK(face["cd"]["a_reason"] == "CD not evaluated (--cd-every 0)");
  // SSME_h of the double prediction is 0.1 h in both runs: differences 0 for h = 1..3.
  for (const json& d : comparison["entries"][1]["regions"]["face"]["ssme_h"]["difference"]) {
    CHECK(d.get<double>() == Approx(0).margin(1e-5));
  }
  const std::string markdown = ReadFileToString(markdown_path.string());
  CHECK(Contains(markdown, "| double | Double speed | face | 0.200 | 0.250 | -0.050 | "));
  // The same through leaderboard.json files and through --a / --b sets of results files.
  const RunResult boards =
      Run(fmt::format("compare {}/leaderboard.json {}/leaderboard.json", a.string(), b.string()));
  CHECK(boards.code == 0);
  CHECK(boards.out.substr(boards.out.find("\nentry")) == run.out.substr(run.out.find("\nentry")));
  const RunResult sets =
      Run(fmt::format("compare --a {0}/results/double.json --b "
                      "{1}/results/double.json {1}/results/exact.json",
                      a.string(), b.string()));
  CHECK(sets.code == 0);
  CHECK(Contains(sets.out, "Only in B: exact\n"));
  // Two entries still pair sequence by sequence (protocol 8.3); a run against a file is refused.
  const RunResult entries =
      Run(fmt::format("compare {0}/results/double.json "
                      "{0}/results/exact.json",
                      a.string()));
  CHECK(entries.code == 0);
  CHECK(Contains(entries.out, "| face | SSME (px) | 1 |"));
  CHECK(Run(fmt::format("compare {} {}/results/exact.json", a.string(), b.string())).code == 2);
  CHECK(Run(fmt::format("compare {}", a.string())).code == 2);
  CHECK(Run(fmt::format("compare --a {}/results/exact.json", a.string())).code == 2);
}

TEST_CASE("--export-maps and --export-cd-ply: the library's files for the --heatmaps frames") {
  const fs::path root = MakePlaneTree("exports");
  const fs::path plain = root / "plain", out = root / "out";
  const std::string args = fmt::format(
      "--gt {} --pred {} --windows 3 --cd-alignment none --heatmaps 0,4,99 --heatmap-max 0.8",
      (root / "gt").string(), (root / "pred").string());
  REQUIRE(Run(args + " --quiet --out " + plain.string()).code == 0);
  const RunResult run =
      Run(args + " --export-maps png,tiff,flo --export-cd-ply --quiet --out " + out.string());
  INFO(run.err);
  REQUIRE(run.code == 0);
  // The exports change no number and no other file.
  for (const auto& [name, bytes] : Outputs(plain)) {
    INFO(name);
    CHECK(ReadFileToString((out / name).string()) == bytes);
  }
  const fs::path dir = out / "exports" / "double";
  // Frame 0 of the double prediction: mean |f - f'| over h = 1..3 of 0.1 h = 0.2 px everywhere
  // covered; the PNG is error_maps/'s (the run's scale, 0.8 px); flows of window (0, 1): GT 0.1 px
  // and prediction 0.2 px to the right.
  const cv::Mat tiff = cv::imread((dir / "s1_000000.tiff").string(), cv::IMREAD_UNCHANGED);
  REQUIRE(tiff.type() == CV_32FC1);
  REQUIRE(tiff.cols == 64);
  CHECK(tiff.at<float>(24, 32) == Approx(0.2).epsilon(1e-4));
  CHECK(std::isnan(tiff.at<float>(0, 0)));  // outside the plane's image
  CHECK(ReadFileToString((dir / "s1_000000.png").string()) ==
        ReadFileToString((out / "error_maps" / "double" / "s1_000000.png").string()));
  const cv::Mat gt_flow = cv::readOpticalFlow((dir / "s1_000000_gt.flo").string());
  const cv::Mat pred_flow = cv::readOpticalFlow((dir / "s1_000000_pred.flo").string());
  REQUIRE(gt_flow.type() == CV_32FC2);
  CHECK(gt_flow.at<cv::Vec2f>(24, 32)[0] == Approx(0.1).epsilon(1e-4));
  CHECK(pred_flow.at<cv::Vec2f>(24, 32)[0] == Approx(0.2).epsilon(1e-4));
  CHECK(gt_flow.at<cv::Vec2f>(24, 32)[1] == Approx(0).margin(1e-6));
  const json sidecar = ReadJson(dir / "s1_000000.json");
  CHECK(sidecar["vmax"] == 0.8);
  CHECK(sidecar["tiff"] == "s1_000000.tiff");
  CHECK(sidecar["flow_h"] == 1);
  // Per-vertex CD of frame 4 without alignment: the GT plane is at x + 0.8 mm, the prediction at
  // x + 1.6 mm, so the 7 GT vertices of the first column lie 0.8 mm beyond the prediction's edge
  // and every other one on it.
  const std::vector<ErrorPlyVertex> ply = ReadErrorPly(dir / "s1_000004_cd.ply");
  REQUIRE(ply.size() == 63);
  int at_edge = 0;
  for (const ErrorPlyVertex& v : ply) {
    if (std::abs(v.x - (-40 + 0.8)) < 1e-4) {
      CHECK(v.error == Approx(0.8).epsilon(1e-4));
      ++at_edge;
    } else {
      CHECK(v.error == Approx(0).margin(1e-4));
    }
  }
  CHECK(at_edge == 7);
  for (const char* file : {"s1_000000_cd.ply", "s1_000004.png", "s1_000004.tiff"}) {
    CHECK(fs::exists(dir / file));
  }
  CHECK_FALSE(fs::exists(dir / "s1_000099.png"));  // frame 99 does not exist
  // A cached pair whose exports are gone is evaluated again; otherwise the cache answers.
  fs::remove(dir / "s1_000004_cd.ply");
  const std::string rerun =
      args + " --export-maps png,tiff,flo --export-cd-ply --out " + out.string();
  CHECK(Contains(Run(rerun).err, "1 pairs evaluated, 1 taken from the cache"));
  CHECK(fs::exists(dir / "s1_000004_cd.ply"));
  CHECK(Contains(Run(rerun).err, "0 pairs evaluated, 2 taken from the cache"));
  // Usage errors.
  const std::string base = fmt::format("--gt {} --pred {} --out {}", (root / "gt").string(),
                                       (root / "pred").string(), (root / "bad").string());
  CHECK(Run(base + " --export-maps png").code == 2);  // no --heatmaps
  CHECK(Run(base + " --heatmaps 0 --export-maps jpg").code == 2);
  CHECK(Run(base + " --heatmaps 0 --export-maps flo --export-flow-h 0").code == 2);
  CHECK(Run(base + " --heatmaps 0 --windows 3 --export-maps flo --export-flow-h 4").code == 2);
}
