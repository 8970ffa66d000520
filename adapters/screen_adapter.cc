// The screen adapter (protocol 5): vertices already in original-image pixels (3DDFA-V2, PRNet,
// SADRNet dumps), orthographic rays along the depth axis.

#include <fmt/format.h>

#include "adapters/adapter_common.h"
#include "adapters/camera_conventions.h"
#include "core/error.h"

namespace ssme {
namespace adapter_internal {

namespace {

// The view vertex (x, y_img, d) of ScreenConvention: the axes (x right, y down, d away) are those
// of the OpenCV camera frame, so the set is a right-handed, unmirrored copy of the face whatever
// the handedness of the file (3DDFA-V2's (x, H - y, z toward the viewer) is right-handed, PRNet's
// raw (x, y down, z toward the viewer) is left-handed) -- provided the options describe the file.
class ScreenConverter : public FrameConverter {
 public:
  explicit ScreenConverter(ScreenConvention convention) : convention_(convention) {}

  MeshFrame Convert(std::vector<Eigen::Vector3f> vertices, const std::string&,
                    const std::string&) const override {
    for (Eigen::Vector3f& v : vertices) v = convention_.Apply(v);
    return MeshFrame{std::move(vertices), OrthographicCamera{}};
  }

 private:
  ScreenConvention convention_;
};

}  // namespace

std::unique_ptr<const FrameConverter> MakeScreenConverter(const AdapterContext& context) {
  const auto& options = *context.options;
  return std::make_unique<ScreenConverter>(MakeScreenConvention(
      options.at("y_flip").get<std::string>(), options.at("depth").get<std::string>(),
      context.gt_height, context.seq_dir + ": method.json options"));
}

}  // namespace adapter_internal
}  // namespace ssme
