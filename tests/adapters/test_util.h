#pragma once

// Helpers of the adapter tests: a scratch folder, plain-text writers (so the tests do not depend on
// the io writers they exercise), and a small face-like surface with NoW keypoints.

#include <fmt/format.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/topology.h"

namespace ssme::test {

namespace fs = std::filesystem;

inline std::string ScratchDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / fmt::format("ssme_adapters_{}_{}", name, getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

inline void WriteText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline void WriteObjText(const std::string& path, const std::vector<Eigen::Vector3f>& vertices,
                         const std::vector<Triangle>& triangles) {
  std::string text;
  for (const auto& v : vertices)
    text += fmt::format("v {:.9g} {:.9g} {:.9g}\n", v.x(), v.y(), v.z());
  for (const auto& t : triangles) text += fmt::format("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  WriteText(path, text);
}

inline void WriteBin(const std::string& path, const std::vector<Eigen::Vector3f>& vertices) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  for (const auto& v : vertices) out.write(reinterpret_cast<const char*>(v.data()), 12);
}

inline std::string MatrixJson(const Eigen::Matrix3d& m) {
  return fmt::format(
      "[[{:.17g}, {:.17g}, {:.17g}], [{:.17g}, {:.17g}, {:.17g}], [{:.17g}, {:.17g}, "
      "{:.17g}]]",
      m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2));
}

inline std::string VectorJson(const Eigen::Vector3d& v) {
  return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", v.x(), v.y(), v.z());
}

// The K that metrical-tracker stores for camera `c` of the original image after cropping the box
// (x0, y0, size) and resizing it to 512 px: u_p = (u - x0 + 0.5) 512 / size - 0.5 (the mpt
// adapter's convention, docs/adapters.md).
inline Eigen::Matrix3d MptProcessedK(double fx, double fy, double cx, double cy, double x0,
                                     double y0, double size) {
  const double scale = 512 / size;
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = fx * scale;
  k(1, 1) = fy * scale;
  k(0, 2) = (cx - x0 + 0.5) * scale - 0.5;
  k(1, 2) = (cy - y0 + 0.5) * scale - 0.5;
  return k;
}

// An n x n grid over [-80, 80]^2 mm in (x, y) with z = 100 - sqrt(130^2 - x^2 - y^2): a cap
// bulging towards -z, i.e. towards a camera on the -z side looking along +z with x right, y down
// (the OpenCV frame). Triangles: two per grid cell.
struct FaceSurface {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Triangle> triangles;
  std::vector<uint32_t> keypoints;  // NoW order, as vertex ids
};

inline FaceSurface MakeFaceSurface(int n = 21) {
  FaceSurface face;
  auto index = [n](int i, int j) { return static_cast<uint32_t>(j * n + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = -80 + 160.0 * i / (n - 1), y = -80 + 160.0 * j / (n - 1);
      const double z = -std::sqrt(130.0 * 130.0 - x * x - y * y) + 100;
      face.vertices.emplace_back(x, y, z);
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      face.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      face.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  }
  // Subject's right eye is on the image left (-x) for a camera looking at the face; eyes above
  // (smaller y) the nose and mouth.
  auto nearest = [&](double x, double y) {
    const int i = static_cast<int>(std::lround((x + 80) / 160.0 * (n - 1)));
    const int j = static_cast<int>(std::lround((y + 80) / 160.0 * (n - 1)));
    return index(i, j);
  };
  face.keypoints = {nearest(-48, -32), nearest(-16, -32), nearest(16, -32), nearest(48, -32),
                    nearest(0, 16),    nearest(-32, 40),  nearest(32, 40)};
  return face;
}

inline std::string TopologyJson(const std::string& name, size_t num_vertices,
                                const std::vector<uint32_t>& keypoints, bool with_regions = true,
                                const std::vector<Triangle>* triangles = nullptr) {
  std::string face;
  for (size_t i = 0; i < num_vertices; ++i) face += (i ? ", " : "") + std::to_string(i);
  std::string json = fmt::format("{{\"name\": \"{}\", \"num_vertices\": {}", name, num_vertices);
  if (with_regions) json += fmt::format(", \"regions\": {{\"face\": [{}]}}", face);
  if (!keypoints.empty()) {
    json += ", \"keypoints7\": [";
    for (size_t k = 0; k < keypoints.size(); ++k) {
      json += fmt::format("{}{{\"vertex\": {}}}", k ? ", " : "", keypoints[k]);
    }
    json += "]";
  }
  if (triangles) {
    json += ", \"triangles\": [";
    for (size_t k = 0; k < triangles->size(); ++k) {
      const auto& t = (*triangles)[k];
      json += fmt::format("{}[{}, {}, {}]", k ? ", " : "", t[0], t[1], t[2]);
    }
    json += "]";
  }
  return json + "}";
}

}  // namespace ssme::test
