#include "io/file_io.h"

#include <fmt/format.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace ssme;

TEST_CASE("ProbeFolder: absent, a folder, or a problem that names itself") {
  const fs::path dir = fs::temp_directory_path() / fmt::format("ssme_probe_folder_{}", ::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir / "folder");
  std::ofstream(dir / "file") << "x\n";
  fs::create_symlink("loop", dir / "loop");
  fs::create_symlink("nowhere", dir / "dangling");
  fs::create_directory_symlink("folder", dir / "link_to_folder");

  CHECK(ProbeFolder((dir / "absent").string()).kind == FolderProbe::Kind::kAbsent);
  CHECK(ProbeFolder((dir / "absent").string()).problem.empty());
  CHECK(ProbeFolder((dir / "folder").string()).kind == FolderProbe::Kind::kFolder);
  // A link to a folder is a folder (the readers follow links).
  CHECK(ProbeFolder((dir / "link_to_folder").string()).kind == FolderProbe::Kind::kFolder);
  const std::pair<const char*, const char*> problems[] = {
      {"file", "a regular file, not a folder"},
      {"loop", "a symbolic-link loop"},
      {"dangling", "a dangling symbolic link"},
      {"file/meshes", "not a folder (a component of the path is a file)"}};
  for (const auto& [name, problem] : problems) {
    INFO(name);
    const FolderProbe probe = ProbeFolder((dir / name).string());
    CHECK(probe.kind == FolderProbe::Kind::kProblem);
    CHECK(probe.problem == problem);
  }
  // A folder without read permission; root reads it anyway, so that case needs another user
  // (tests/e2e/cli_tools_test.cc runs ssme_eval as nobody for it).
  if (::geteuid() != 0) {
    fs::permissions(dir / "folder", fs::perms::none);
    const FolderProbe locked = ProbeFolder((dir / "folder").string());
    fs::permissions(dir / "folder", fs::perms::owner_all);
    CHECK(locked.kind == FolderProbe::Kind::kProblem);
    CHECK(locked.problem == "unreadable (Permission denied)");
  }
  fs::remove_all(dir);
}
