#include "core/thread_policy.h"

#include <unistd.h>

#include <cstdlib>

namespace ssme {

void UsePassiveOpenMpWaitPolicy(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (setenv("OMP_WAIT_POLICY", "PASSIVE", 1) != 0) return;
  // /proc/self/exe: the running binary itself, whatever argv[0] or PATH say.
  execv("/proc/self/exe", argv);
  // Only reached if execv failed: run on under the default policy.
}

}  // namespace ssme
