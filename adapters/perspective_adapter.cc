// The perspective adapter (protocol 5): FlowFace-style meshes with OpenCV cameras, the canonical
// form.

#include <fmt/format.h>

#include <filesystem>
#include <map>

#include "adapters/adapter_common.h"
#include "adapters/camera_conventions.h"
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
  std::optional<PinholeCamera> shared;
  if (file.camera) {
    shared = PinholeInGtPixels(ToPinholeCamera(*file.camera, path + ": camera"), file.width,
                               file.height, context.gt_width, context.gt_height);
  }
  std::map<std::string, Camera> cameras;
  for (const auto& [frame, mesh_file] : context.present) {
    const auto it = file.frames.find(frame);
    if (it != file.frames.end()) {
      cameras[frame] =
          PinholeInGtPixels(ToPinholeCamera(it->second, path + ": frames." + frame), file.width,
                            file.height, context.gt_width, context.gt_height);
    } else if (shared) {
      cameras[frame] = *shared;
    } else {
      throw InputError(
          fmt::format("{}: frame {} has no camera in {} (neither \"frames\".\"{}\" "
                      "nor a shared \"camera\")",
                      mesh_file, frame, path, frame));
    }
  }
  return std::make_unique<PerFrameCameraConverter>(std::move(cameras), path);
}

}  // namespace adapter_internal
}  // namespace ssme
