// libFuzzer target: the prediction adapters' side files (perspective cameras.json, ortho_crop
// cams.json, mpt tracker.json, hrn hrn_cams.json), through the converter factories and Convert on
// two present frames. The first byte picks the adapter; the rest is the file. Each factory must
// return a converter or throw InputError; Convert must give finite cameras or throw InputError.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "adapters/adapter_common.h"
#include "core/error.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace ai = ssme::adapter_internal;
  if (size < 1) return 0;
  const int which = data[0] % 4;
  static const char* kFiles[] = {"cameras.json", "cams.json", "tracker.json", "hrn_cams.json"};
  const std::filesystem::path dir = std::filesystem::path(ssme::fuzz::ScratchDir()) / "seq";
  std::filesystem::create_directories(dir);
  for (const char* name : kFiles) std::filesystem::remove(dir / name);
  ssme::fuzz::WriteFile((dir / kFiles[which]).string(), ssme::fuzz::AsText(data + 1, size - 1));

  static const nlohmann::ordered_json options = nlohmann::ordered_json::object();
  ai::AdapterContext context;
  context.seq_dir = dir.string();
  context.gt_width = 64;
  context.gt_height = 48;
  context.options = &options;
  context.present = {{"000000", "meshes/000000.obj"}, {"000001", "meshes/000001.obj"}};
  try {
    std::unique_ptr<const ai::FrameConverter> converter;
    switch (which) {
      case 0:
        converter = ai::MakePerspectiveConverter(context);
        break;
      case 1:
        converter = ai::MakeOrthoCropConverter(context);
        break;
      case 2:
        converter = ai::MakeMptConverter(context);
        break;
      default:
        converter = ai::MakeHrnConverter(context);
        break;
    }
    for (const auto& [frame, file] : context.present) {
      converter->Convert({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, frame, file);
    }
  } catch (const ssme::InputError&) {
  }
  return 0;
}
