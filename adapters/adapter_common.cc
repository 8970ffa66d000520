#include "adapters/adapter_common.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/error.h"

namespace ssme {
namespace adapter_internal {

namespace {

void Flatten(const nlohmann::ordered_json& value, std::vector<double>* out,
             const std::string& where, int depth) {
  if (depth > 4) throw InputError(fmt::format("{}: arrays nested too deeply", where));
  if (value.is_array()) {
    for (const auto& item : value) Flatten(item, out, where, depth + 1);
    return;
  }
  if (!value.is_number()) {
    throw InputError(fmt::format("{}: expected numbers, found {}", where, value.dump()));
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw InputError(fmt::format("{}: non-finite number", where));
  out->push_back(x);
}

}  // namespace

std::vector<double> FlattenNumbers(const nlohmann::ordered_json& value, size_t count,
                                   const std::string& where) {
  std::vector<double> numbers;
  Flatten(value, &numbers, where, 0);
  if (numbers.size() != count) {
    throw InputError(
        fmt::format("{}: expected {} numbers, found {}", where, count, numbers.size()));
  }
  return numbers;
}

Eigen::Matrix3d Matrix3FromJson(const nlohmann::ordered_json& value, const std::string& where) {
  const std::vector<double> n = FlattenNumbers(value, 9, where);
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = n[3 * r + c];
  }
  return m;
}

Eigen::Vector3d Vector3FromJson(const nlohmann::ordered_json& value, const std::string& where) {
  const std::vector<double> n = FlattenNumbers(value, 3, where);
  return {n[0], n[1], n[2]};
}

double NumberFromJson(const nlohmann::ordered_json& value, const std::string& where) {
  return FlattenNumbers(value, 1, where)[0];
}

const nlohmann::ordered_json& Member(const nlohmann::ordered_json& object, const std::string& key,
                                     const std::string& where) {
  if (!object.is_object()) throw InputError(fmt::format("{}: expected a JSON object", where));
  const auto it = object.find(key);
  if (it == object.end()) throw InputError(fmt::format("{}: missing \"{}\"", where, key));
  return *it;
}

PinholeCamera FoldPixelAffine(const PinholeCamera& camera, double sx, double sy, double ox,
                              double oy) {
  PinholeCamera folded = camera;
  folded.fx = sx * camera.fx;
  folded.cx = sx * camera.cx + ox;
  folded.fy = sy * camera.fy;
  folded.cy = sy * camera.cy + oy;
  return folded;
}

void CheckAffine(const Eigen::Matrix3d& transform, const std::string& where) {
  if (std::abs(transform(2, 0)) > 1e-9 || std::abs(transform(2, 1)) > 1e-9 ||
      std::abs(transform(2, 2) - 1) > 1e-9) {
    throw InputError(fmt::format(
        "{}: last row is [{}, {}, {}], not [0, 0, 1]: a crop transform must be affine (pass "
        "skimage's tform.params, original -> crop pixels, column vectors)",
        where, transform(2, 0), transform(2, 1), transform(2, 2)));
  }
  const double det = transform.topLeftCorner<2, 2>().determinant();
  if (!(std::abs(det) > 1e-12)) throw InputError(fmt::format("{}: transform is singular", where));
}

PinholeCamera TransformPixels(const PinholeCamera& camera, const Eigen::Matrix3d& pixel_transform,
                              const std::string& where) {
  CheckAffine(pixel_transform, where);
  const Eigen::Matrix2d m = pixel_transform.topLeftCorner<2, 2>();
  if (!(m.determinant() > 0)) {
    throw InputError(fmt::format("{}: the transform reflects the image (det {:.6g} <= 0)", where,
                                 m.determinant()));
  }
  // T K = [[m F, m c + t], [0, 1]] with F = diag(fx, fy). RQ: m F = W Q, W upper triangular with
  // positive diagonal, Q = [[c, -s], [s, c]]; then T K = K' Q3 with K' = [[W, m c + t], [0, 1]].
  const Eigen::Matrix2d mf = m * Eigen::Vector2d(camera.fx, camera.fy).asDiagonal();
  const double w11 = mf.row(1).norm();
  const Eigen::Vector2d row1 = mf.row(1).transpose() / w11;  // (s, c)
  Eigen::Matrix2d q;
  q << row1.y(), -row1.x(), row1.x(), row1.y();
  const Eigen::Matrix2d w = mf * q.transpose();
  if (std::abs(w(0, 1)) > 1e-6 * std::max(std::abs(w(0, 0)), w11) || !(w(0, 0) > 0)) {
    throw InputError(fmt::format(
        "{}: the transform shears the image (skew {:.3g} px): it must be a rotation, scale and "
        "translation",
        where, w(0, 1)));
  }
  const Eigen::Vector2d principal =
      m * Eigen::Vector2d(camera.cx, camera.cy) + pixel_transform.topRightCorner<2, 1>();
  PinholeCamera out = camera;
  out.fx = w(0, 0);
  out.fy = w11;
  out.cx = principal.x();
  out.cy = principal.y();
  Eigen::Matrix3d q3 = Eigen::Matrix3d::Identity();
  q3.topLeftCorner<2, 2>() = q;
  out.cam_from_world.rotation = q3 * camera.cam_from_world.rotation;
  out.cam_from_world.translation = q3 * camera.cam_from_world.translation;
  if (!camera.distortion.IsZero() && !q.isIdentity(1e-12)) {
    throw InputError(fmt::format(
        "{}: a rotating crop transform cannot be combined with lens distortion", where));
  }
  return out;
}

PinholeCamera HrnCamera(double focal, double center, double camera_distance, double crop_size,
                        const Eigen::Matrix3d& tform, const std::string& where) {
  PinholeCamera crop;
  crop.fx = crop.fy = focal;
  crop.cx = center;
  crop.cy = crop_size - 1 - center;
  crop.cam_from_world.rotation = Eigen::Vector3d(1, -1, -1).asDiagonal();
  crop.cam_from_world.translation = Eigen::Vector3d(0, 0, camera_distance);
  // Checked before the crop transform composes it, which would turn an overflow into a
  // misleading complaint about the transform.
  if (const std::string problem = CameraRangeProblem(crop); !problem.empty()) {
    throw InputError(
        fmt::format("{}: the crop camera of focal, center, camera_distance and "
                    "crop_size is out of range: {} (protocol 1.6)",
                    where, problem));
  }
  CheckAffine(tform, where);
  return TransformPixels(crop, tform.inverse(), where);
}

PerFrameCameraConverter::PerFrameCameraConverter(std::map<std::string, Camera> cameras,
                                                 std::string side_file, double vertex_scale)
    : cameras_(std::move(cameras)), side_file_(std::move(side_file)), vertex_scale_(vertex_scale) {}

MeshFrame PerFrameCameraConverter::Convert(std::vector<Eigen::Vector3f> vertices,
                                           const std::string& frame,
                                           const std::string& file) const {
  const auto it = cameras_.find(frame);
  if (it == cameras_.end()) {
    throw InputError(fmt::format("{}: frame {} has no entry in {}", file, frame, side_file_));
  }
  // Cameras composed from the side file's numbers (a DECA scale, an HRN focal length) can leave
  // the range of finite flows although every number read was finite.
  if (const std::string problem = CameraRangeProblem(it->second); !problem.empty()) {
    throw InputError(
        fmt::format("{}: frame {}: the camera made from its entry is out of range: {} "
                    "(protocol 1.6)",
                    side_file_, frame, problem));
  }
  if (vertex_scale_ != 1) {
    for (Eigen::Vector3f& v : vertices) v = (vertex_scale_ * v.cast<double>()).cast<float>();
  }
  return MeshFrame{std::move(vertices), it->second};
}

std::string RequireSideFile(const AdapterContext& context, const std::string& name,
                            const std::string& what) {
  const std::string path = (std::filesystem::path(context.seq_dir) / name).string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(fmt::format("{}: does not exist, but {} (frame {}) needs its {}", path,
                                 context.present.front().second, context.present.front().first,
                                 what));
  }
  return path;
}

const nlohmann::ordered_json& FramesObject(const nlohmann::ordered_json& json,
                                           const std::string& path) {
  const auto& frames = Member(json, "frames", path);
  if (!frames.is_object()) throw InputError(fmt::format("{}: \"frames\" must be an object", path));
  return frames;
}

const nlohmann::ordered_json& FrameEntry(const nlohmann::ordered_json& frames,
                                         const std::string& frame, const std::string& mesh_file,
                                         const std::string& path, const std::string& noun,
                                         const std::string& fields) {
  const auto it = frames.find(frame);
  if (it == frames.end()) {
    throw InputError(fmt::format("{}: frame {} has no {} in {} (\"frames\".\"{}\": {})", mesh_file,
                                 frame, noun, path, frame, fields));
  }
  return *it;
}

std::vector<std::string> SplitWhitespace(const std::string& line) {
  std::vector<std::string> tokens;
  std::istringstream in(line);
  std::string token;
  while (in >> token) tokens.push_back(token);
  return tokens;
}

bool IsFile(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

}  // namespace adapter_internal
}  // namespace ssme
