#pragma once

// Multiface KRT camera files (SPEC 5): blocks of 9 lines per camera: name; 3 lines of K;
// 1 line of 5 distortion numbers (k1 k2 p1 p2 k3); 3 lines of [R|t] (world to camera, t in mm);
// one blank line (optional after the last block).

#include <string>
#include <vector>

#include "core/camera.h"

namespace ssme {

struct KrtCamera {
  std::string name;
  PinholeCamera camera;
};

// Throws InputError naming the file and line for a missing line, a wrong number count, non-finite
// numbers, non-zero skew, a non-rotation R (|R^T R - I| > 1e-4 or det < 0), duplicate names.
std::vector<KrtCamera> ReadKrt(const std::string& path);
std::vector<KrtCamera> ParseKrt(const std::string& text, const std::string& source_name);
void WriteKrt(const std::string& path, const std::vector<KrtCamera>& cameras);

}  // namespace ssme
