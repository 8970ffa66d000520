// libFuzzer target: the JSON files of protocol 5 read from disk (ReadJsonFile + the schema checks
// of benchmark.json, method.json, cameras.json and topology descriptors). The first byte picks the
// reader; the rest is the file. Each reader must return or throw InputError.
#include <cstddef>
#include <cstdint>

#include "core/error.h"
#include "io/dataset_json.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const int which = data[0] % 5;
  const std::string path = ssme::fuzz::ScratchDir() + "/input.json";
  ssme::fuzz::WriteFile(path, ssme::fuzz::AsText(data + 1, size - 1));
  try {
    switch (which) {
      case 0:
        ssme::ReadBenchmarkJson(path);
        break;
      case 1:
        ssme::ReadMethodJson(path);
        break;
      case 2:
        ssme::ReadCamerasJson(path);
        break;
      case 3:
        ssme::ReadTopologyJson(path);
        break;
      default:
        ssme::ReadJsonFile(path, ssme::kMaxCameraJsonBytes);
        break;
    }
  } catch (const ssme::InputError&) {
  }
  return 0;
}
