// libFuzzer target: the OBJ parser must either return a valid mesh or throw InputError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "core/mesh.h"
#include "io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const ssme::TriangleMesh mesh =
        ssme::ParseObj(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.obj");
    ssme::ValidateMesh(mesh, "fuzz.obj");  // a parsed mesh must already be valid
  } catch (const ssme::InputError&) {
  }
  return 0;
}
