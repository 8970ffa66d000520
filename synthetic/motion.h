#pragma once

// Randomness, identities, expressions and head motion of the synthetic set (synthetic/README.md).
//
// A topology's rest point p (canonical frame, mm; face_model.h) becomes, at frame t,
//   x_t(p) = world_from_canonical_t * (identity(p) + expression(p, w_t))
// where identity(p) = scale .* p + field(p) (a subject's shape), expression(p, w) the sum of the
// four expression displacements at activations w = (jaw_open, smile, blink, cheek_puff), and
// world_from_canonical_t the head pose (a rotation about the neck pivot, then a translation).
// Every field is smooth (Gaussian RBFs, smoothstep blends), so every topology deforms alike.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <random>
#include <string_view>
#include <vector>

#include "core/camera.h"

namespace ssme::synthetic {

// Portable randomness: std::mt19937_64 is specified bit for bit; the distributions are not, so
// uniforms take the top 53 bits and normals use Box-Muller on them.
class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1): (engine() >> 11) * 2^-53.
  double Uniform();
  double Uniform(double a, double b) { return a + (b - a) * Uniform(); }
  // Standard normal, Box-Muller: sqrt(-2 ln(1 - u1)) cos(2 pi u2) (the sine half is kept for the
  // next call).
  double Normal();
  Eigen::Vector3d Normal3() {
    const double x = Normal(), y = Normal(), z = Normal();
    return {x, y, z};
  }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0;
};

// A seed for the stream `label` of a run with `seed` (FNV-1a of the label, mixed by SplitMix64),
// so that the streams do not depend on the order in which things are generated.
uint64_t DeriveSeed(uint64_t seed, std::string_view label);

// d(x) = sum_k exp(-1/2 sum_i ((x_i - c_ki) / sigma_ki)^2) d_k.
struct RbfField {
  struct Bump {
    Eigen::Vector3d centre, sigma, displacement;
  };
  std::vector<Bump> bumps;
  Eigen::Vector3d Evaluate(const Eigen::Vector3d& x) const;
};

// A random smooth field of `count` bumps centred on the face (|x| <= 60, -80 <= y <= 70 mm,
// z = 40 mm), widths 15-35 mm, displacements N(0, amplitude^2) per axis.
RbfField RandomField(Rng& rng, int count, double amplitude);

struct Identity {
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  RbfField field;
  Eigen::Vector3d Apply(const Eigen::Vector3d& p) const {
    return scale.cwiseProduct(p) + field.Evaluate(p);
  }
};

// A subject: per-axis scale 1 + N(0, 0.04^2) (clamped to +-0.1) and a 6-bump field of 3 mm.
Identity RandomIdentity(Rng& rng);

// Activations in [0, 1] (a little above for a strong expression): jaw_open, smile, blink, puff.
using ExpressionWeights = std::array<double, 4>;
inline constexpr int kJawOpen = 0, kSmile = 1, kBlink = 2, kCheekPuff = 3;

// Displacement of rest point p (canonical frame) under activations w:
//   jaw open   rotation of the jaw by 16 deg * w about the hinge axis (x axis through y = -5,
//              z = -30 mm), weighted by a smoothstep below the mouth line (y = -42.6 mm between the
//              inner lips, rising behind the mouth corners to the jaw line; 2 mm blend at the
//              lips);
//   smile      mouth corners (61, 291) out 7, up 5, back 4 mm (sigma 12 mm), cheeks up 3 mm;
//   blink      upper lids (159, 386) down 6.5 mm over the eye width (cos^2 window), Gaussian
//              3 mm in y, so the lower lids barely move;
//   cheek puff cheeks (near 207, 427) out 6 mm and forward 3 mm (sigma 16 mm).
Eigen::Vector3d ExpressionDisplacement(const Eigen::Vector3d& p, const ExpressionWeights& w);

// The neck pivot of the head rotation, canonical frame (mm).
inline const Eigen::Vector3d kNeckPivot(0, -70, -40);

struct HeadPose {
  double yaw = 0, pitch = 0, roll = 0;                    // degrees; R = Ry(yaw) Rx(pitch) Rz(roll)
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // mm
  // x_world = R (x - pivot) + pivot + translation.
  Rigid3d WorldFromCanonical() const;
};

struct ScriptParams {
  int num_frames = 60;
  int emphasis = kJawOpen;    // the expression the sequence performs (the Multiface segment)
  double yaw_amplitude = 15;  // degrees
  double extreme_yaw = 0;     // != 0: one extra yaw swing of this many degrees (detector failure)
};

// Per-frame activations and head pose at 30 fps. Activation events are raised cosines
// A sin^2(pi (t - t0) / d): the emphasised expression twice (A in [0.7, 1], d in [24, 45] frames),
// each other one with probability 1/2 (A in [0.2, 0.5]), blinks every 45-100 frames (d = 8, A = 1).
// Pose: yaw = a sin(2 pi t / T1 + phi1) + 0.3 a sin(2 pi t / T2 + phi2), T in [60, 150] frames;
// pitch 7 deg and roll 4 deg likewise; translation 6 mm per axis; an extreme swing adds a raised
// cosine of extreme_yaw degrees over 36 frames in the middle of the sequence.
struct SequenceScript {
  std::vector<ExpressionWeights> weights;
  std::vector<HeadPose> poses;
};
SequenceScript MakeScript(const ScriptParams& params, Rng& rng);

// A temporally smooth noise with standard deviation about sigma: sum of 4 sinusoids of random
// phase and periods in [period, 4 period] frames, amplitude sigma sqrt(2 / 4).
std::vector<double> SmoothNoise(Rng& rng, int num_frames, double sigma, double period);

}  // namespace ssme::synthetic
