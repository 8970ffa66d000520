#include "python/src/array_frames.h"

#include <fmt/format.h>

#include <cstring>
#include <stdexcept>

namespace ssme::python {

namespace {

template <typename Scalar>
void ReadStridedFrame(const StridedVertices& view, size_t t, std::vector<Eigen::Vector3f>* out) {
  const char* frame = view.data + static_cast<std::ptrdiff_t>(t) * view.strides[0];
  for (size_t i = 0; i < view.vertices; ++i) {
    const char* vertex = frame + static_cast<std::ptrdiff_t>(i) * view.strides[1];
    Eigen::Vector3f& x = (*out)[i];
    for (int c = 0; c < 3; ++c) {
      Scalar value;
      std::memcpy(&value, vertex + c * view.strides[2], sizeof value);
      x[c] = static_cast<float>(value);
    }
  }
}

}  // namespace

std::vector<Eigen::Vector3f> StridedVertices::Frame(size_t t) const {
  std::vector<Eigen::Vector3f> vertices_of_frame(vertices);
  if (is_double) {
    ReadStridedFrame<double>(*this, t, &vertices_of_frame);
  } else {
    ReadStridedFrame<float>(*this, t, &vertices_of_frame);
  }
  return vertices_of_frame;
}

ArrayFrameSource::ArrayFrameSource(StridedVertices vertices, std::vector<Triangle> triangles,
                                   std::vector<FrameCamera> cameras, std::vector<bool> present)
    : vertices_(vertices),
      triangles_(std::move(triangles)),
      cameras_(std::move(cameras)),
      present_(std::move(present)) {
  if (cameras_.size() != 1 && cameras_.size() != vertices_.frames) {
    throw std::invalid_argument(
        fmt::format("{} cameras for {} frames", cameras_.size(), vertices_.frames));
  }
  if (!present_.empty() && present_.size() != vertices_.frames) {
    throw std::invalid_argument(
        fmt::format("{} presence flags for {} frames", present_.size(), vertices_.frames));
  }
}

bool ArrayFrameSource::HasFrame(size_t t) const {
  return t < vertices_.frames && (present_.empty() || present_[t]);
}

MeshFrame ArrayFrameSource::LoadFrame(size_t t) const {
  if (!HasFrame(t)) throw std::out_of_range(fmt::format("frame {} is not present", t));
  const FrameCamera& camera = cameras_[cameras_.size() == 1 ? 0 : t];
  MeshFrame frame{vertices_.Frame(t), camera.camera};
  if (camera.screen) {
    for (Eigen::Vector3f& v : frame.vertices) v = camera.screen->Apply(v);
  }
  return frame;
}

std::string ArrayFrameSource::FrameName(size_t t) const { return std::to_string(t); }

}  // namespace ssme::python
