// The perspective adapter (SPEC 5): FlowFace-style meshes with OpenCV cameras, the canonical form.

#include <fmt/format.h>

#include <filesystem>
#include <map>

#include "adapters/adapter_common.h"
#include "core/error.h"
#include "io/dataset_json.h"

namespace ssme {
namespace adapter_internal {

std::unique_ptr<const FrameConverter> MakePerspectiveConverter(const AdapterContext& context) {
  const std::string path = RequireSideFile(context, "cameras.json", "camera");
  const CamerasFile file = ReadCamerasJson(path);
  if (file.width <= 0 || file.height <= 0) {
    throw InputError(
        fmt::format("{}: \"image_size\" [W, H] of the prediction's image is required", path));
  }
  if (file.camera && !file.frames.empty()) {
    throw InputError(fmt::format("{}: has both \"camera\" and \"frames\"; use one", path));
  }
  // GT pixel u <-> prediction pixel u_p = (u + 0.5) W_p / W - 0.5 (SPEC 5), so
  // u = (u_p + 0.5) W / W_p - 0.5: scale W / W_p, offset 0.5 W / W_p - 0.5.
  const double sx = static_cast<double>(context.gt_width) / file.width;
  const double sy = static_cast<double>(context.gt_height) / file.height;
  std::optional<PinholeCamera> shared;
  if (file.camera) {
    shared = FoldPixelAffine(ToPinholeCamera(*file.camera, path + ": camera"), sx, sy,
                             0.5 * sx - 0.5, 0.5 * sy - 0.5);
  }
  std::map<std::string, Camera> cameras;
  for (const auto& [frame, mesh_file] : context.present) {
    const auto it = file.frames.find(frame);
    if (it != file.frames.end()) {
      cameras[frame] = FoldPixelAffine(ToPinholeCamera(it->second, path + ": frames." + frame), sx,
                                       sy, 0.5 * sx - 0.5, 0.5 * sy - 0.5);
    } else if (shared) {
      cameras[frame] = *shared;
    } else {
      throw InputError(
          fmt::format("{}: frame {} has no camera in {} (neither \"frames\".\"{}\" "
                      "nor a shared \"camera\")",
                      mesh_file, frame, path, frame));
    }
  }
  return std::make_unique<PerFrameCameraConverter>(std::move(cameras), "cameras.json");
}

}  // namespace adapter_internal
}  // namespace ssme
