// The ortho_crop adapter (protocol 5): DECA / EMOCA FLAME meshes with the orthographic camera
// [s, tx, ty] of their crop, mapped back to the original image.

#include <fmt/format.h>

#include <filesystem>
#include <map>

#include "adapters/adapter_common.h"
#include "adapters/camera_conventions.h"
#include "core/error.h"
#include "io/dataset_json.h"

namespace ssme {
namespace adapter_internal {

std::unique_ptr<const FrameConverter> MakeOrthoCropConverter(const AdapterContext& context) {
  const std::string path = RequireSideFile(context, "cams.json", "cam and tform");
  const nlohmann::ordered_json json = ReadJsonFile(path, kMaxCameraJsonBytes);
  const auto& options = *context.options;
  const double prescale = options.contains("prescale") ? options.at("prescale").get<double>() : 1;
  const auto& frames = FramesObject(json, path);
  std::map<std::string, Camera> cameras;
  for (const auto& [frame, mesh_file] : context.present) {
    const auto& entry =
        FrameEntry(frames, frame, mesh_file, path, "entry", "cam, tform, crop_size");
    const std::string where = fmt::format("{}: frames.{}", path, frame);
    const std::vector<double> cam = FlattenNumbers(Member(entry, "cam", where), 3, where + ".cam");
    const Eigen::Matrix3d tform = Matrix3FromJson(Member(entry, "tform", where), where + ".tform");
    double crop_size = 0;
    if (entry.contains("crop_size")) {
      crop_size = NumberFromJson(entry.at("crop_size"), where + ".crop_size");
    } else if (json.contains("crop_size")) {
      crop_size = NumberFromJson(json.at("crop_size"), path + ": crop_size");
    } else {
      throw InputError(fmt::format("{}: missing \"crop_size\" (DECA / EMOCA: 224)", where));
    }
    cameras[frame] =
        CheckedOrthoCropCamera(cam[0], cam[1], cam[2], tform, crop_size, prescale, where);
  }
  return std::make_unique<PerFrameCameraConverter>(std::move(cameras), path);
}

}  // namespace adapter_internal
}  // namespace ssme
