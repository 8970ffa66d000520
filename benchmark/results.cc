#include "benchmark/results.h"

namespace ssme {

std::string ToolVersion() {
#ifdef SSME_VERSION
  return SSME_VERSION;
#else
  return "unknown";
#endif
}

}  // namespace ssme
