#pragma once

// Internals shared by the adapters (not part of the public adapter API): JSON number helpers, the
// per-adapter frame converters and the pixel-grid folding every adapter uses to express its camera
// in GT pixels (protocol 5).

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/sequence.h"

namespace ssme {
namespace adapter_internal {

// Every number of `value` (nested arrays are flattened row-major, so numpy's .tolist() of a
// (3,3), (1,3,3), (3,1) or (3,) array all work) as exactly `count` finite doubles, else InputError
// "<where>: <what>".
std::vector<double> FlattenNumbers(const nlohmann::ordered_json& value, size_t count,
                                   const std::string& where);
Eigen::Matrix3d Matrix3FromJson(const nlohmann::ordered_json& value, const std::string& where);
Eigen::Vector3d Vector3FromJson(const nlohmann::ordered_json& value, const std::string& where);
double NumberFromJson(const nlohmann::ordered_json& value, const std::string& where);
// object[key], InputError naming `where` and the key when it is absent.
const nlohmann::ordered_json& Member(const nlohmann::ordered_json& object, const std::string& key,
                                     const std::string& where);

// A camera whose pixels are p_gt = scale .* p + offset of the camera's own pixels p (per axis):
// fx' = sx fx, cx' = sx cx + ox (likewise y). Distortion acts on normalised coordinates and is
// unchanged.
PinholeCamera FoldPixelAffine(const PinholeCamera& camera, double sx, double sy, double ox,
                              double oy);

// A 3x3 pixel transform [[M, m], [0, 0, 1]] (column vectors). InputError naming `where` if the last
// row is not (0, 0, 1) within 1e-9 or M is singular.
void CheckAffine(const Eigen::Matrix3d& transform, const std::string& where);

// A pinhole camera (zero skew, K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], cam_from_world) whose
// pixels are mapped by the affine `pixel_transform` T (3x3, column vectors: p' = T [p; 1]). T K is
// written as K' Q with Q a rotation about the optical axis (RQ decomposition of T's 2x2 block), so
// the result is K' with cam_from_world' = Q cam_from_world. InputError naming `where` if T is not
// affine, reflects (det <= 0) or introduces skew (|skew| > 1e-6 max(fx', fy')), i.e. T must be a
// rotation + per-axis scale + translation, as the similarity crops of HRN / DECA are.
PinholeCamera TransformPixels(const PinholeCamera& camera, const Eigen::Matrix3d& pixel_transform,
                              const std::string& where);

// The hrn camera (docs/adapters.md): R0 = diag(1, -1, -1), t0 = (0, 0, camera_distance),
// K_crop = [[f, 0, c], [0, f, crop_size - 1 - c], [0, 0, 1]], mapped to original pixels by
// inv(tform) (TransformPixels).
PinholeCamera HrnCamera(double focal, double center, double camera_distance, double crop_size,
                        const Eigen::Matrix3d& tform, const std::string& where);

// Converts a predicted mesh's vertices (as read from `file`) into the frame the metrics consume.
// Implementations are immutable after construction (LoadFrame runs concurrently).
class FrameConverter {
 public:
  virtual ~FrameConverter() = default;
  virtual MeshFrame Convert(std::vector<Eigen::Vector3f> vertices, const std::string& frame,
                            const std::string& file) const = 0;
};

struct AdapterContext {
  std::string seq_dir;              // <method>/<sequence id>
  int gt_width = 0, gt_height = 0;  // GT evaluation image (benchmark.json image_size)
  const nlohmann::ordered_json* options = nullptr;  // method.json options (validated)
  // (frame name, mesh file) of every present frame, in GT order.
  std::vector<std::pair<std::string, std::string>> present;
};

// The converter of the adapters whose side file gives the camera of each frame: attaches the
// frame's camera (InputError "<mesh>: frame F has no entry in <side_file>" for a frame without
// one) and multiplies the vertices by vertex_scale (a unit conversion; 1 leaves them untouched).
class PerFrameCameraConverter : public FrameConverter {
 public:
  PerFrameCameraConverter(std::map<std::string, Camera> cameras, std::string side_file,
                          double vertex_scale = 1);
  MeshFrame Convert(std::vector<Eigen::Vector3f> vertices, const std::string& frame,
                    const std::string& file) const override;

 private:
  std::map<std::string, Camera> cameras_;
  std::string side_file_;
  double vertex_scale_;
};

// <seq_dir>/<name>, which must be a regular file, else InputError "<path>: does not exist, but
// <mesh> (frame F) needs its <what>" naming the first present frame.
std::string RequireSideFile(const AdapterContext& context, const std::string& name,
                            const std::string& what);

// The "frames" object of side file `path` (InputError if absent or not an object), and its entry
// for `frame`: InputError "<mesh_file>: frame F has no <noun> in <path> ("frames"."F": <fields>)"
// if there is none.
const nlohmann::ordered_json& FramesObject(const nlohmann::ordered_json& json,
                                           const std::string& path);
const nlohmann::ordered_json& FrameEntry(const nlohmann::ordered_json& frames,
                                         const std::string& frame, const std::string& mesh_file,
                                         const std::string& path, const std::string& noun,
                                         const std::string& fields);

// Each factory reads the adapter's side files up front and throws InputError naming the file and
// the frame when a present mesh has no camera / cams / crop entry.
std::unique_ptr<const FrameConverter> MakePerspectiveConverter(const AdapterContext& context);
std::unique_ptr<const FrameConverter> MakeScreenConverter(const AdapterContext& context);
std::unique_ptr<const FrameConverter> MakeOrthoCropConverter(const AdapterContext& context);
std::unique_ptr<const FrameConverter> MakeMptConverter(const AdapterContext& context);
std::unique_ptr<const FrameConverter> MakeHrnConverter(const AdapterContext& context);

// The white-space separated tokens of a line (KRT, frame_list.txt, transform files).
std::vector<std::string> SplitWhitespace(const std::string& line);

// Whether `path` is a regular file (symbolic links followed); false when it cannot be checked.
bool IsFile(const std::filesystem::path& path);

}  // namespace adapter_internal
}  // namespace ssme
