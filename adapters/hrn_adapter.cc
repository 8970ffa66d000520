// The hrn adapter (docs/adapters.md): HRN / Deep3DFaceRecon BFM meshes with the fixed perspective
// camera of their 224 crop, mapped back to the original image by the crop transform.

#include <fmt/format.h>

#include <filesystem>
#include <map>

#include "adapters/adapter_common.h"
#include "core/error.h"
#include "io/dataset_json.h"

namespace ssme {
namespace adapter_internal {

namespace {

double PositiveMember(const nlohmann::ordered_json& json, const std::string& key,
                      const std::string& path) {
  const double value = NumberFromJson(Member(json, key, path), path + ": " + key);
  if (!(value > 0)) throw InputError(fmt::format("{}: {} must be positive", path, key));
  return value;
}

}  // namespace

std::unique_ptr<const FrameConverter> MakeHrnConverter(const AdapterContext& context) {
  const std::string path = RequireSideFile(context, "hrn_cams.json", "crop transform");
  const nlohmann::ordered_json json = ReadJsonFile(path, kMaxCameraJsonBytes);
  const double focal = PositiveMember(json, "focal", path);
  const double center = PositiveMember(json, "center", path);
  const double distance = PositiveMember(json, "camera_distance", path);
  const double crop_size = PositiveMember(json, "crop_size", path);
  const auto& frames = FramesObject(json, path);
  std::map<std::string, Camera> cameras;
  for (const auto& [frame, mesh_file] : context.present) {
    const auto& entry = FrameEntry(frames, frame, mesh_file, path, "entry", "tform");
    const std::string where = fmt::format("{}: frames.{}.tform", path, frame);
    const Eigen::Matrix3d tform = Matrix3FromJson(Member(entry, "tform", where), where);
    cameras[frame] = HrnCamera(focal, center, distance, crop_size, tform, where);
  }
  return std::make_unique<PerFrameCameraConverter>(std::move(cameras), path);
}

}  // namespace adapter_internal
}  // namespace ssme
