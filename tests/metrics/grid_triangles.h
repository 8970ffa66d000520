#pragma once

// Test helper shared by the brute-force protocol references (ssme_reference.cc,
// chamfer_reference.cc), which keep their distance from the library's own test fixtures.

#include <cstdint>
#include <vector>

#include "core/mesh.h"

namespace ssme::test {

// The triangles of an nx x ny vertex grid (row-major vertex order), two per cell; `flip` picks the
// other cell diagonal, so one surface can be given two triangulations.
inline std::vector<Triangle> GridTriangles(int nx, int ny, bool flip) {
  std::vector<Triangle> tris;
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const uint32_t a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      if (flip) {
        tris.push_back({a, b, c});
        tris.push_back({b, d, c});
      } else {
        tris.push_back({a, b, d});
        tris.push_back({a, d, c});
      }
    }
  }
  return tris;
}

}  // namespace ssme::test
