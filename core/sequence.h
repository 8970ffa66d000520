#pragma once

// A sequence of frames as the metrics consume it: a shared triangle list and, per frame index
// t = 0..F-1 of the GT frame list (protocol 1), the vertices and the camera of that frame.
// Frames are loaded on demand so that memory does not grow with the sequence length.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"

namespace ssme {

// Two consecutive listed frames whose numbers differ by a step unlike the sequence's usual one
// (protocol 5.6).
struct FrameGap {
  std::string from, to;  // frame names
  int64_t step = 0;      // number of `to` minus number of `from`
  bool operator==(const FrameGap&) const = default;
};

// The spacing of a sequence's frame numbers (protocol 5.6): the usual step (none unless every
// frame name is digits and there are at least 2 frames) and the gaps.
struct FrameSpacing {
  std::optional<int64_t> step;
  std::vector<FrameGap> gaps;
};

struct MeshFrame {
  // Vertices in the frame the camera maps from (world, FLAME space, screen space...). For CD these
  // are also the 3D vertex set: adapters make them right-handed (protocol 5).
  std::vector<Eigen::Vector3f> vertices;
  Camera camera;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // F: the number of frame slots, equal to the GT sequence's frame count.
  virtual size_t NumFrames() const = 0;
  // False for a missing predicted frame (protocol 2.9). GT sources have every frame.
  virtual bool HasFrame(size_t t) const = 0;
  // Loads frame t (HasFrame(t) must hold). Throws InputError naming the file and the problem.
  // Must be safe to call from several threads for different t.
  virtual MeshFrame LoadFrame(size_t t) const = 0;
  // The triangles shared by every frame.
  virtual const std::vector<Triangle>& Triangles() const = 0;
  // The name of frame t (e.g. "000102") for messages and results.
  virtual std::string FrameName(size_t t) const = 0;
};

// A FrameSource over frames held in memory; used by tests, the synthetic generator and smoothing.
class InMemoryFrameSource : public FrameSource {
 public:
  InMemoryFrameSource(std::vector<Triangle> triangles, std::vector<std::optional<MeshFrame>> frames,
                      std::vector<std::string> names = {});
  size_t NumFrames() const override { return frames_.size(); }
  bool HasFrame(size_t t) const override { return t < frames_.size() && frames_[t].has_value(); }
  MeshFrame LoadFrame(size_t t) const override;
  const std::vector<Triangle>& Triangles() const override { return triangles_; }
  std::string FrameName(size_t t) const override;

 private:
  std::vector<Triangle> triangles_;
  std::vector<std::optional<MeshFrame>> frames_;
  std::vector<std::string> names_;
};

}  // namespace ssme
