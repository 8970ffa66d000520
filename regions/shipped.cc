#include "regions/shipped.h"

#include <fmt/format.h>

#include <filesystem>

#include "core/error.h"
#include "io/dataset_json.h"

namespace ssme {

namespace fs = std::filesystem;

std::string ShippedRegionsDir() {
  if (const char* dir = std::getenv("SSME_REGIONS_DIR")) return dir;
  return SSME_REGIONS_DIR;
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
