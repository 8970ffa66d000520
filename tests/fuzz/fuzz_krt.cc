// libFuzzer target: the KRT parser must either return cameras or throw InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "io/krt.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    ssme::ParseKrt(std::string(reinterpret_cast<const char*>(data), size), "fuzz_KRT");
  } catch (const ssme::InputError&) {
  }
  return 0;
}
