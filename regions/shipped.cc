#include "regions/shipped.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "io/dataset_json.h"

namespace ssme {

namespace fs = std::filesystem;

std::string ShippedRegionsDir() {
  if (const char* dir = std::getenv("SSME_REGIONS_DIR"); dir != nullptr && *dir != '\0') {
    return dir;
  }
  // Build and install trees share one layout, <prefix>/bin/<program> beside
  // <prefix>/share/ssme/regions (the build copies the descriptors there), so neither bakes in a
  // source path and an installed tree can be moved as a whole.
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "share/ssme/regions";
  return (exe.parent_path().parent_path() / "share" / "ssme" / "regions").string();
}

std::vector<std::string> ShippedTopologyNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(ShippedRegionsDir(), ec)) {
    std::error_code item_ec;
    if (item.path().extension() == ".json" && item.is_regular_file(item_ec)) {
      names.push_back(item.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string ResolveTopologyPath(const std::string& reference, const std::string& base_dir,
                                const std::string& where) {
  if (reference.empty()) throw InputError(fmt::format("{}: \"topology\" is empty", where));
  std::error_code ec;
  const fs::path relative = fs::path(base_dir) / reference;
  if (fs::is_regular_file(relative, ec)) return relative.string();
  // Shipped names are plain names, never paths: "../x" must not escape regions/.
  if (reference.find('/') == std::string::npos && reference.find('\\') == std::string::npos &&
      reference != "." && reference != "..") {
    for (const std::string& name : {reference, reference + ".json"}) {
      const fs::path shipped = fs::path(ShippedRegionsDir()) / name;
      if (fs::is_regular_file(shipped, ec)) return shipped.string();
    }
  }
  throw InputError(fmt::format(
      "{}: topology \"{}\" is neither a file relative to {} nor a descriptor shipped in {}", where,
      reference, base_dir, ShippedRegionsDir()));
}

Topology LoadTopology(const std::string& reference, const std::string& base_dir,
                      const std::string& where) {
  return ReadTopologyJson(ResolveTopologyPath(reference, base_dir, where));
}

}  // namespace ssme
