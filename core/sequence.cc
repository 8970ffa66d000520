#include "core/sequence.h"

#include <fmt/format.h>

#include "core/error.h"

namespace ssme {

InMemoryFrameSource::InMemoryFrameSource(std::vector<Triangle> triangles,
                                         std::vector<std::optional<MeshFrame>> frames,
                                         std::vector<std::string> names)
    : triangles_(std::move(triangles)), frames_(std::move(frames)), names_(std::move(names)) {}

MeshFrame InMemoryFrameSource::LoadFrame(size_t t) const {
  if (!HasFrame(t)) throw InputError(fmt::format("frame {} is not available", FrameName(t)));
  return *frames_[t];
}

std::string InMemoryFrameSource::FrameName(size_t t) const {
  if (t < names_.size()) return names_[t];
  return fmt::format("{:06d}", t);
}

}  // namespace ssme
