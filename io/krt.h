#pragma once

// Multiface KRT camera files (protocol 5): blocks of 9 lines per camera: name; 3 lines of K;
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

// fx = K00, fy = K11, cx = K02, cy = K12; distortion -> Distortion::coeffs[0..4] (OpenCV order);
// cam_from_world = (R, t) as written (not re-orthonormalised). Blank lines between blocks are
// allowed; a camera name is one token. Throws InputError "<file>:<line>: <problem>" for a missing
// line, a wrong number count, non-finite numbers, non-zero skew K01 (or K10), a third K row other
// than 0 0 1, non-positive focal lengths, a non-rotation R (|R^T R - I|_F > 1e-4 or det < 0),
// duplicate names, and a file without cameras.
std::vector<KrtCamera> ReadKrt(const std::string& path);
std::vector<KrtCamera> ParseKrt(const std::string& text, const std::string& source_name);
// Same layout, numbers in shortest round-trip form (ReadKrt(WriteKrt(c)) == c exactly); a camera
// with k4..k6 distortion cannot be written (InputError).
void WriteKrt(const std::string& path, const std::vector<KrtCamera>& cameras);

}  // namespace ssme
