// Output sets and the folder lock (protocol 6.6, 6.7): what is published, what is swept, what
// readers refuse, and that a second writer is turned away while the first lives.
#include "io/output_set.h"

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "io/file_io.h"

namespace fs = std::filesystem;
using ssme::InputError;
using ssme::OutputFolderLock;
using ssme::OutputSetWriter;
using ssme::UsageError;

namespace {

fs::path FreshFolder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("ssme_output_set_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

const std::vector<std::string> kRunPlaces = {"leaderboard.json", "report.html", "results/",
                                             "error_maps/"};

void PublishRun(const fs::path& out,
                const std::vector<std::pair<std::string, std::string>>& files) {
  OutputSetWriter set(out.string(), kRunPlaces);
  for (const auto& [path, bytes] : files) set.Stage(path, bytes);
  set.Publish();
}

}  // namespace

TEST_CASE("a published set lists every file with its size, and nothing is left staged") {
  const fs::path out = FreshFolder("publish");
  PublishRun(out, {{"results/a.json", "{\"a\": 1}\n"},
                   {"error_maps/a/s_0.png", "png"},
                   {"leaderboard.json", "{}\n"}});
  const auto set = ssme::ReadOutputSet(out.string());
  REQUIRE(set);
  REQUIRE(set->size() == 3);
  CHECK((*set)[0].path == "error_maps/a/s_0.png");
  CHECK((*set)[0].bytes == 3);
  CHECK((*set)[1].path == "leaderboard.json");
  CHECK((*set)[2].path == "results/a.json");
  CHECK((*set)[2].bytes == 9);
  CHECK(Read(out / "results/a.json") == "{\"a\": 1}\n");
  CHECK_FALSE(fs::exists(out / ".staging"));
  CHECK_NOTHROW(ssme::CheckCurrentOutput((out / "results/a.json").string()));
  CHECK_NOTHROW(ssme::CheckCurrentOutput((out / "leaderboard.json").string()));
}

TEST_CASE("a new set deletes what the previous one had and it has not, in its own places only") {
  const fs::path out = FreshFolder("sweep");
  PublishRun(out, {{"results/a.json", "a"},
                   {"results/b.json", "b"},
                   {"error_maps/b/s_0.png", "p"},
                   {"report.html", "old"}});
  ssme::WriteFileAtomic((out / "results/stray.json").string(), "from a killed run");
  ssme::WriteFileAtomic((out / "notes.txt").string(), "the user's");
  ssme::WriteFileAtomic((out / "cache/a/s.json").string(), "record");
  PublishRun(out, {{"results/a.json", "a2"}, {"leaderboard.json", "{}"}});
  CHECK(Read(out / "results/a.json") == "a2");
  CHECK_FALSE(fs::exists(out / "results/b.json"));
  CHECK_FALSE(fs::exists(out / "results/stray.json"));
  CHECK_FALSE(fs::exists(out / "error_maps/b"));  // emptied folders go too
  CHECK_FALSE(fs::exists(out / "report.html"));
  CHECK(Read(out / "notes.txt") == "the user's");
  CHECK(Read(out / "cache/a/s.json") == "record");
  const auto set = ssme::ReadOutputSet(out.string());
  REQUIRE(set);
  CHECK(set->size() == 2);
}

TEST_CASE("a writer that never publishes leaves the previous set as it was") {
  const fs::path out = FreshFolder("abandon");
  PublishRun(out, {{"results/a.json", "a"}, {"leaderboard.json", "board"}});
  const std::string before = Read(out / ssme::kOutputSetFile);
  {
    OutputSetWriter set(out.string(), kRunPlaces);
    set.Stage("results/a.json", "new a");
    set.Stage("leaderboard.json", "new board");
    // destroyed without Publish: a run that failed while rendering
  }
  CHECK(Read(out / ssme::kOutputSetFile) == before);
  CHECK(Read(out / "results/a.json") == "a");
  CHECK(Read(out / "leaderboard.json") == "board");
  CHECK_FALSE(fs::exists(out / ".staging"));
}

TEST_CASE("a leaderboard rebuild keeps the results it was given and leaves the others unlisted") {
  const fs::path out = FreshFolder("keep");
  PublishRun(out, {{"results/a.json", "a"},
                   {"results/b.json", "b"},
                   {"error_maps/a/s_0.png", "p"},
                   {"leaderboard.json", "board"}});
  OutputSetWriter set(out.string(), {"leaderboard.json", "report.html", "figures/"},
                      [](const std::string& path) {
                        return path == "results/a.json" || path.starts_with("error_maps/a/");
                      });
  set.Stage("leaderboard.json", "board of a");
  set.Publish();
  const auto listed = ssme::ReadOutputSet(out.string());
  REQUIRE(listed);
  REQUIRE(listed->size() == 3);
  CHECK((*listed)[0].path == "error_maps/a/s_0.png");
  CHECK((*listed)[2].path == "results/a.json");
  CHECK(Read(out / "results/b.json") == "b");  // not deleted: a rebuild owns no results
  CHECK_NOTHROW(ssme::CheckCurrentOutput((out / "results/a.json").string()));
  CHECK_THROWS_WITH(ssme::CheckCurrentOutput((out / "results/b.json").string()),
                    Catch::Contains("results/b.json: not part of the current output set"));
}

TEST_CASE("readers refuse files of an unfinished set, unlisted files and changed files") {
  const fs::path out = FreshFolder("readers");
  PublishRun(out, {{"results/a.json", "a"}, {"leaderboard.json", "board"}});
  SECTION("a file the set does not list") {
    ssme::WriteFileAtomic((out / "results/old.json").string(), "stale");
    CHECK_THROWS_WITH(ssme::CheckCurrentOutput((out / "results/old.json").string()),
                      Catch::Contains("old.json: not part of the current output set") &&
                          Catch::Contains("an earlier run wrote it"));
  }
  SECTION("a listed file whose size changed") {
    ssme::WriteFileAtomic((out / "results/a.json").string(), "edited");
    CHECK_THROWS_WITH(ssme::CheckCurrentOutput((out / "results/a.json").string()),
                      Catch::Contains("changed since") && Catch::Contains("1 bytes listed, 6"));
  }
  SECTION("no output_set.json in a folder laid out as an output folder") {
    fs::remove(out / ssme::kOutputSetFile);
    CHECK_THROWS_AS(ssme::CheckCurrentOutput((out / "results/a.json").string()), InputError);
    CHECK_THROWS_WITH(ssme::CheckCurrentOutput((out / "leaderboard.json").string()),
                      Catch::Contains("holds no complete output set"));
  }
  SECTION("a results file collected outside any output folder") {
    const fs::path loose = FreshFolder("loose");
    ssme::WriteFileAtomic((loose / "results/a.json").string(), "a");
    CHECK_NOTHROW(ssme::CheckCurrentOutput((loose / "results/a.json").string()));
    CHECK_NOTHROW(ssme::CheckCurrentOutput((loose / "x.json").string()));
  }
  SECTION("a malformed list") {
    ssme::WriteFileAtomic((out / ssme::kOutputSetFile).string(), "{\"schema\": \"other\"}");
    CHECK_THROWS_WITH(ssme::ReadOutputSet(out.string()), Catch::Contains("output_set.json"));
  }
}

TEST_CASE("one writer per output folder, in this process and across processes") {
  const fs::path out = FreshFolder("lock");
  {
    const OutputFolderLock first(out.string());
    CHECK_THROWS_AS(OutputFolderLock(out.string()), UsageError);
    CHECK_THROWS_WITH(OutputFolderLock((out / ".").string()),
                      Catch::Contains("being written by another evaluation"));
  }
  CHECK_NOTHROW(OutputFolderLock(out.string()));  // released with its holder

  // A child holds the lock until the parent has tried.
  int ready[2], done[2];
  REQUIRE(::pipe(ready) == 0);
  REQUIRE(::pipe(done) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    int code = 0;
    try {
      const OutputFolderLock held(out.string());
      char c = 1;
      if (::write(ready[1], &c, 1) != 1) code = 1;
      if (::read(done[0], &c, 1) != 1) code = 1;
    } catch (...) {
      code = 2;
    }
    ::_exit(code);
  }
  char c = 0;
  REQUIRE(::read(ready[0], &c, 1) == 1);
  CHECK_THROWS_WITH(OutputFolderLock(out.string()),
                    Catch::Contains("being written by another ssme_eval") &&
                        Catch::Contains("process " + std::to_string(child)) &&
                        Catch::Contains(".ssme_eval.lock"));
  REQUIRE(::write(done[1], &c, 1) == 1);
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK_NOTHROW(OutputFolderLock(out.string()));  // the kernel released it with the child
  for (int fd : {ready[0], ready[1], done[0], done[1]}) ::close(fd);
}
