// libFuzzer target: JSON parsing + topology schema checks must either succeed or throw InputError.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/dataset_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nlohmann::ordered_json json = nlohmann::ordered_json::parse(data, data + size, nullptr, false);
  if (json.is_discarded()) return 0;
  try {
    ssme::ParseTopologyJson(json, "fuzz.json");
  } catch (const ssme::InputError&) {
  }
  return 0;
}
