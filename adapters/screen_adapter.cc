// The screen adapter (SPEC 5): vertices already in original-image pixels (3DDFA-V2, PRNet,
// SADRNet dumps), orthographic rays along the depth axis.

#include <fmt/format.h>

#include "adapters/adapter_common.h"
#include "core/error.h"

namespace ssme {
namespace adapter_internal {

namespace {

// View vertex (x, y_img, d): y_img = y | H - y | H - 1 - y, d = -z (larger-is-closer) or z, so that
// d points away from the camera. The axes (x right, y down, d away) are those of the OpenCV camera
// frame, so the set is a right-handed, unmirrored copy of the face whatever the handedness of the
// file (3DDFA-V2's (x, H - y, z toward the viewer) is right-handed, PRNet's raw (x, y down, z
// toward the viewer) is left-handed) -- provided the options describe the file.
class ScreenConverter : public FrameConverter {
 public:
  ScreenConverter(double y_scale, double y_offset, double depth_sign)
      : y_scale_(y_scale), y_offset_(y_offset), depth_sign_(depth_sign) {}

  MeshFrame Convert(std::vector<Eigen::Vector3f> vertices, const std::string&,
                    const std::string&) const override {
    for (Eigen::Vector3f& v : vertices) {
      v = Eigen::Vector3d(v.x(), y_offset_ + y_scale_ * v.y(), depth_sign_ * v.z()).cast<float>();
    }
    return MeshFrame{std::move(vertices), OrthographicCamera{}};
  }

 private:
  double y_scale_, y_offset_, depth_sign_;
};

}  // namespace

std::unique_ptr<const FrameConverter> MakeScreenConverter(const AdapterContext& context) {
  const auto& options = *context.options;
  const std::string y_flip = options.at("y_flip").get<std::string>();
  const std::string depth = options.at("depth").get<std::string>();
  const double h = context.gt_height;
  double scale = 1, offset = 0;
  if (y_flip == "H") {
    scale = -1;
    offset = h;
  } else if (y_flip == "H-1") {
    scale = -1;
    offset = h - 1;
  }
  return std::make_unique<ScreenConverter>(scale, offset, depth == "larger-is-closer" ? -1 : 1);
}

}  // namespace adapter_internal
}  // namespace ssme
