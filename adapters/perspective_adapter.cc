// The perspective adapter (SPEC 5): FlowFace-style meshes with OpenCV cameras, the canonical form.

#include <fmt/format.h>

#include <filesystem>
#include <map>

#include "adapters/adapter_common.h"
#include "core/error.h"
#include "io/dataset_json.h"

namespace ssme {
namespace adapter_internal {

namespace {

class PerspectiveConverter : public FrameConverter {
 public:
  explicit PerspectiveConverter(std::map<std::string, PinholeCamera> cameras)
      : cameras_(std::move(cameras)) {}

  MeshFrame Convert(std::vector<Eigen::Vector3f> vertices, const std::string& frame,
                    const std::string& file) const override {
    const auto it = cameras_.find(frame);
    if (it == cameras_.end()) {
      throw InputError(fmt::format("{}: frame {} has no camera in cameras.json", file, frame));
    }
    return MeshFrame{std::move(vertices), it->second};
  }

 private:
  std::map<std::string, PinholeCamera> cameras_;
};

}  // namespace

std::unique_ptr<const FrameConverter> MakePerspectiveConverter(const AdapterContext& context) {
  const std::string path = (std::filesystem::path(context.seq_dir) / "cameras.json").string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(fmt::format("{}: does not exist, but {} (frame {}) needs its camera", path,
                                 context.present.front().second, context.present.front().first));
  }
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
  std::map<std::string, PinholeCamera> cameras;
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
  return std::make_unique<PerspectiveConverter>(std::move(cameras));
}

}  // namespace adapter_internal
}  // namespace ssme
