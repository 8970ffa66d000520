#pragma once

// A Multiface-like camera rig (synthetic/README.md): portrait 1334 x 2048 cameras, fx about
// 7000 px, about 1 m from the head, looking at the face centre (0, -5, 20) mm of the world frame
// (the canonical frame at rest pose: x to the subject's left, y up, z out of the face).
//   400002  frontal, no distortion
//   400009  40 deg to the subject's left (yaw +40), k1 -0.06 k2 0.25 p1 2e-4 p2 -1e-4
//   400013  40 deg to the subject's right (yaw -40), k1 0.04
//   400027  from below (25 deg), k1 -0.03 k2 0.1
//   400041  15 deg left and 15 deg above, no distortion
// At reduced resolution (scale s < 1) the image is W = round(1334 s) x H = round(2048 s) and
// K scales about pixel centres: f' = s f, c' = (c + 0.5) s - 0.5.

#include <string>
#include <vector>

#include "io/krt.h"

namespace ssme::synthetic {

struct Rig {
  int width = 1334, height = 2048;
  std::vector<KrtCamera> cameras;
};

Rig MultifaceRig(double scale);

}  // namespace ssme::synthetic
