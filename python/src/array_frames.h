#pragma once

// Frame sources over caller-owned memory, for the Python package's array API (docs/python.md).
// A sequence is an (F, V, 3) array of float32 or float64 with any strides (numpy's non-contiguous
// views included): frame t is read from it, rounded to float as a mesh file's vertices are
// (protocol 1.4), when the SSME or CD engine loads the frame. No input is copied as a whole, and
// the engine's memory stays what it is for files (N_H + 1 frames per mesh).
//
// The memory must stay valid and unchanged while a source reads it: the bindings hold the arrays
// for the whole call and release the GIL only around the computation.

#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include "adapters/camera_conventions.h"
#include "core/sequence.h"

namespace ssme::python {

// A read-only (frames, vertices, 3) view; strides in bytes, may be negative.
struct StridedVertices {
  const char* data = nullptr;
  bool is_double = false;
  size_t frames = 0, vertices = 0;
  std::array<std::ptrdiff_t, 3> strides{};

  // The vertices of frame t as floats (float64 rounded to nearest).
  std::vector<Eigen::Vector3f> Frame(size_t t) const;
};

// The camera of one frame. A screen camera (protocol 5.9) converts the vertices before the
// identity orthographic camera sees them, as the screen adapter does.
struct FrameCamera {
  Camera camera;
  std::optional<ScreenConvention> screen;
};

class ArrayFrameSource final : public FrameSource {
 public:
  // `cameras`: one for every frame, or one per frame (entries of missing frames are not read).
  // `present`: empty (every frame present) or one flag per frame. Frame t is named "t".
  ArrayFrameSource(StridedVertices vertices, std::vector<Triangle> triangles,
                   std::vector<FrameCamera> cameras, std::vector<bool> present);

  size_t NumFrames() const override { return vertices_.frames; }
  bool HasFrame(size_t t) const override;
  MeshFrame LoadFrame(size_t t) const override;
  const std::vector<Triangle>& Triangles() const override { return triangles_; }
  std::string FrameName(size_t t) const override;

 private:
  StridedVertices vertices_;
  std::vector<Triangle> triangles_;
  std::vector<FrameCamera> cameras_;
  std::vector<bool> present_;
};

}  // namespace ssme::python
