// The mpt adapter (docs/adapters.md): metrical-tracker meshes with the OpenCV K/R/t of its
// checkpoints, for its processed image (square crop of the padded original, resized).

#include <fmt/format.h>

#include <filesystem>
#include <map>

#include "adapters/adapter_common.h"
#include "core/error.h"
#include "io/dataset_json.h"

namespace ssme {
namespace adapter_internal {

std::unique_ptr<const FrameConverter> MakeMptConverter(const AdapterContext& context) {
  const std::string path = RequireSideFile(context, "tracker.json", "camera");
  const nlohmann::ordered_json json = ReadJsonFile(path, kMaxCameraJsonBytes);
  const auto& options = *context.options;
  const double units =
      options.contains("units_to_mm") ? options.at("units_to_mm").get<double>() : 1;
  const std::vector<double> size =
      FlattenNumbers(Member(json, "image_size", path), 2, path + ": image_size");
  if (!(size[0] > 0 && size[1] > 0)) {
    throw InputError(fmt::format("{}: image_size must be positive", path));
  }
  const auto& crop = Member(json, "crop", path);
  const double x0 = NumberFromJson(Member(crop, "x0", path + ": crop"), path + ": crop.x0");
  const double y0 = NumberFromJson(Member(crop, "y0", path + ": crop"), path + ": crop.y0");
  const double s = NumberFromJson(Member(crop, "size", path + ": crop"), path + ": crop.size");
  if (!(s > 0)) throw InputError(fmt::format("{}: crop.size must be positive", path));
  // Processed pixel u_p = (u - x0 + 0.5) W_p / S - 0.5, so u = (u_p + 0.5) S / W_p - 0.5 + x0.
  const double sx = s / size[0], sy = s / size[1];
  const auto& frames = FramesObject(json, path);
  std::map<std::string, Camera> cameras;
  for (const auto& [frame, mesh_file] : context.present) {
    const auto& entry = FrameEntry(frames, frame, mesh_file, path, "camera", "K, R, t");
    const std::string where = fmt::format("{}: frames.{}", path, frame);
    CameraJson camera;
    camera.K = Matrix3FromJson(Member(entry, "K", where), where + ".K");
    camera.R = Matrix3FromJson(Member(entry, "R", where), where + ".R");
    camera.t = units * Vector3FromJson(Member(entry, "t", where), where + ".t");
    for (const auto& [key, value] : entry.items()) {
      if (key != "K" && key != "R" && key != "t") {
        throw InputError(fmt::format("{}: unknown key \"{}\" (valid: K, R, t)", where, key));
      }
    }
    cameras[frame] = FoldPixelAffine(ToPinholeCamera(camera, where), sx, sy, 0.5 * sx - 0.5 + x0,
                                     0.5 * sy - 0.5 + y0);
  }
  return std::make_unique<PerFrameCameraConverter>(std::move(cameras), path, units);
}

}  // namespace adapter_internal
}  // namespace ssme
