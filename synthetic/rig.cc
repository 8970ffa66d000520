#include "synthetic/rig.h"

#include <cmath>
#include <numbers>

namespace ssme::synthetic {

Rig MultifaceRig(double scale) {
  struct Placement {
    const char* name;
    double yaw, pitch, distance, fx, fy, cx, cy;
    std::array<double, 5> dist;
  };
  const Placement placements[] = {
      {"400002", 0, 0, 1000, 7010, 7008, 668.2, 1021.7, {0, 0, 0, 0, 0}},
      {"400009", 40, 0, 1050, 6980, 6983, 664.9, 1027.3, {-0.06, 0.25, 2e-4, -1e-4, 0}},
      {"400013", -40, 0, 1030, 7040, 7037, 670.4, 1019.8, {0.04, 0, 0, 0, 0}},
      {"400027", 0, -25, 980, 6950, 6951, 666.1, 1025.6, {-0.03, 0.1, 0, 0, 0}},
      {"400041", 15, 15, 1020, 7000, 7002, 667.5, 1023.9, {0, 0, 0, 0, 0}},
  };
  Rig rig;
  rig.width = static_cast<int>(std::lround(1334 * scale));
  rig.height = static_cast<int>(std::lround(2048 * scale));
  const Eigen::Vector3d target(0, -5, 20), up(0, 1, 0);
  for (const Placement& s : placements) {
    const double yaw = s.yaw * std::numbers::pi / 180, pitch = s.pitch * std::numbers::pi / 180;
    const Eigen::Vector3d centre =
        target + s.distance * Eigen::Vector3d(std::sin(yaw) * std::cos(pitch), std::sin(pitch),
                                              std::cos(yaw) * std::cos(pitch));
    // OpenCV axes: z towards the target, x = z cross up (image right = subject's left for the
    // frontal camera), y = z cross x (image down).
    const Eigen::Vector3d z = (target - centre).normalized();
    const Eigen::Vector3d x = z.cross(up).normalized();
    const Eigen::Vector3d y = z.cross(x);
    KrtCamera cam;
    cam.name = s.name;
    cam.camera.cam_from_world.rotation.row(0) = x;
    cam.camera.cam_from_world.rotation.row(1) = y;
    cam.camera.cam_from_world.rotation.row(2) = z;
    cam.camera.cam_from_world.translation = -(cam.camera.cam_from_world.rotation * centre);
    cam.camera.fx = s.fx * scale;
    cam.camera.fy = s.fy * scale;
    cam.camera.cx = (s.cx + 0.5) * scale - 0.5;
    cam.camera.cy = (s.cy + 0.5) * scale - 0.5;
    // OpenCV order k1 k2 p1 p2 k3.
    for (int i = 0; i < 5; ++i) cam.camera.distortion.coeffs[i] = s.dist[i];
    rig.cameras.push_back(cam);
  }
  return rig;
}

}  // namespace ssme::synthetic
