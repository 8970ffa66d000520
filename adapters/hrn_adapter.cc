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

class HrnConverter : public FrameConverter {
 public:
  explicit HrnConverter(std::map<std::string, PinholeCamera> cameras)
      : cameras_(std::move(cameras)) {}

  MeshFrame Convert(std::vector<Eigen::Vector3f> vertices, const std::string& frame,
                    const std::string& file) const override {
    const auto it = cameras_.find(frame);
    if (it == cameras_.end()) {
      throw InputError(fmt::format("{}: frame {} has no entry in hrn_cams.json", file, frame));
    }
    return MeshFrame{std::move(vertices), it->second};
  }

 private:
  std::map<std::string, PinholeCamera> cameras_;
};

double PositiveMember(const nlohmann::ordered_json& json, const std::string& key,
                      const std::string& path) {
  const double value = NumberFromJson(Member(json, key, path), path + ": " + key);
  if (!(value > 0)) throw InputError(fmt::format("{}: {} must be positive", path, key));
  return value;
}

}  // namespace

std::unique_ptr<const FrameConverter> MakeHrnConverter(const AdapterContext& context) {
  const std::string path = (std::filesystem::path(context.seq_dir) / "hrn_cams.json").string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(fmt::format("{}: does not exist, but {} (frame {}) needs its crop transform",
                                 path, context.present.front().second,
                                 context.present.front().first));
  }
  const nlohmann::ordered_json json = ReadJsonFile(path);
  const double focal = PositiveMember(json, "focal", path);
  const double center = PositiveMember(json, "center", path);
  const double distance = PositiveMember(json, "camera_distance", path);
  const double crop_size = PositiveMember(json, "crop_size", path);
  const auto& frames = Member(json, "frames", path);
  if (!frames.is_object()) throw InputError(fmt::format("{}: \"frames\" must be an object", path));
  std::map<std::string, PinholeCamera> cameras;
  for (const auto& [frame, mesh_file] : context.present) {
    const auto it = frames.find(frame);
    if (it == frames.end()) {
      throw InputError(fmt::format("{}: frame {} has no entry in {} (\"frames\".\"{}\": tform)",
                                   mesh_file, frame, path, frame));
    }
    const std::string where = fmt::format("{}: frames.{}.tform", path, frame);
    const Eigen::Matrix3d tform = Matrix3FromJson(Member(*it, "tform", where), where);
    cameras[frame] = HrnCamera(focal, center, distance, crop_size, tform, where);
  }
  return std::make_unique<HrnConverter>(std::move(cameras));
}

}  // namespace adapter_internal
}  // namespace ssme
