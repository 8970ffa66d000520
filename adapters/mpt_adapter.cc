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

namespace {

class MptConverter : public FrameConverter {
 public:
  MptConverter(std::map<std::string, PinholeCamera> cameras, double units_to_mm)
      : cameras_(std::move(cameras)), units_to_mm_(units_to_mm) {}

  MeshFrame Convert(std::vector<Eigen::Vector3f> vertices, const std::string& frame,
                    const std::string& file) const override {
    const auto it = cameras_.find(frame);
    if (it == cameras_.end()) {
      throw InputError(fmt::format("{}: frame {} has no camera in tracker.json", file, frame));
    }
    if (units_to_mm_ != 1) {
      for (Eigen::Vector3f& v : vertices) v = (units_to_mm_ * v.cast<double>()).cast<float>();
    }
    return MeshFrame{std::move(vertices), it->second};
  }

 private:
  std::map<std::string, PinholeCamera> cameras_;
  double units_to_mm_;
};

}  // namespace

std::unique_ptr<const FrameConverter> MakeMptConverter(const AdapterContext& context) {
  const std::string path = (std::filesystem::path(context.seq_dir) / "tracker.json").string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(fmt::format("{}: does not exist, but {} (frame {}) needs its camera", path,
                                 context.present.front().second, context.present.front().first));
  }
  const nlohmann::ordered_json json = ReadJsonFile(path);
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
  const auto& frames = Member(json, "frames", path);
  if (!frames.is_object()) throw InputError(fmt::format("{}: \"frames\" must be an object", path));
  std::map<std::string, PinholeCamera> cameras;
  for (const auto& [frame, mesh_file] : context.present) {
    const auto it = frames.find(frame);
    if (it == frames.end()) {
      throw InputError(fmt::format("{}: frame {} has no camera in {} (\"frames\".\"{}\": K, R, t)",
                                   mesh_file, frame, path, frame));
    }
    const std::string where = fmt::format("{}: frames.{}", path, frame);
    CameraJson camera;
    camera.K = Matrix3FromJson(Member(*it, "K", where), where + ".K");
    camera.R = Matrix3FromJson(Member(*it, "R", where), where + ".R");
    camera.t = units * Vector3FromJson(Member(*it, "t", where), where + ".t");
    for (const auto& [key, value] : it->items()) {
      if (key != "K" && key != "R" && key != "t") {
        throw InputError(fmt::format("{}: unknown key \"{}\" (valid: K, R, t)", where, key));
      }
    }
    cameras[frame] = FoldPixelAffine(ToPinholeCamera(camera, where), sx, sy, 0.5 * sx - 0.5 + x0,
                                     0.5 * sy - 0.5 + y0);
  }
  return std::make_unique<MptConverter>(std::move(cameras), units);
}

}  // namespace adapter_internal
}  // namespace ssme
