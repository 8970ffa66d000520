// The ortho_crop adapter (SPEC 5): DECA / EMOCA FLAME meshes with the orthographic camera
// [s, tx, ty] of their crop, mapped back to the original image.

#include <fmt/format.h>

#include <Eigen/LU>
#include <filesystem>
#include <map>

#include "adapters/adapter_common.h"
#include "core/error.h"
#include "io/dataset_json.h"

namespace ssme {
namespace adapter_internal {

OrthographicCamera OrthoCropCamera(double s, double tx, double ty, const Eigen::Matrix3d& tform,
                                   double crop_size, double prescale) {
  // x_ndc = s (X + tx), y_ndc = -s (Y + ty), depth = -s Z; c = (ndc + 1) crop_size / 2;
  // pixel = (M c + m) / prescale with [M m] = inv(tform).
  const Eigen::Matrix3d original_from_crop = tform.inverse();
  const Eigen::Matrix2d m = original_from_crop.topLeftCorner<2, 2>();
  const Eigen::Vector2d offset = original_from_crop.topRightCorner<2, 1>();
  const double k = crop_size / 2;
  OrthographicCamera camera;
  camera.A.setZero();
  camera.A.topLeftCorner<2, 2>() = (k * s / prescale) * m * Eigen::Vector2d(1, -1).asDiagonal();
  camera.A(2, 2) = -s;
  camera.b.head<2>() = (m * (k * Eigen::Vector2d(s * tx + 1, 1 - s * ty)) + offset) / prescale;
  camera.b.z() = 0;
  return camera;
}

std::unique_ptr<const FrameConverter> MakeOrthoCropConverter(const AdapterContext& context) {
  const std::string path = RequireSideFile(context, "cams.json", "cam and tform");
  const nlohmann::ordered_json json = ReadJsonFile(path);
  const auto& options = *context.options;
  const double prescale = options.contains("prescale") ? options.at("prescale").get<double>() : 1;
  const auto& frames = FramesObject(json, path);
  std::map<std::string, Camera> cameras;
  for (const auto& [frame, mesh_file] : context.present) {
    const auto& entry =
        FrameEntry(frames, frame, mesh_file, path, "entry", "cam, tform, crop_size");
    const std::string where = fmt::format("{}: frames.{}", path, frame);
    const std::vector<double> cam = FlattenNumbers(Member(entry, "cam", where), 3, where + ".cam");
    if (!(cam[0] > 0)) {
      throw InputError(fmt::format("{}.cam: scale s = {} must be positive", where, cam[0]));
    }
    const Eigen::Matrix3d tform = Matrix3FromJson(Member(entry, "tform", where), where + ".tform");
    CheckAffine(tform, where + ".tform");
    double crop_size = 0;
    if (entry.contains("crop_size")) {
      crop_size = NumberFromJson(entry.at("crop_size"), where + ".crop_size");
    } else if (json.contains("crop_size")) {
      crop_size = NumberFromJson(json.at("crop_size"), path + ": crop_size");
    } else {
      throw InputError(fmt::format("{}: missing \"crop_size\" (DECA / EMOCA: 224)", where));
    }
    if (!(crop_size > 0)) throw InputError(fmt::format("{}: crop_size must be positive", where));
    cameras[frame] = OrthoCropCamera(cam[0], cam[1], cam[2], tform, crop_size, prescale);
  }
  return std::make_unique<PerFrameCameraConverter>(std::move(cameras), "cams.json");
}

}  // namespace adapter_internal
}  // namespace ssme
