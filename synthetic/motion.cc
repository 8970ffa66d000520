#include "synthetic/motion.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace ssme::synthetic {
namespace {

using std::numbers::pi;  // not a pi: generator.cc has one, and unity builds join the files

double SmoothStep(double x) {
  const double t = std::clamp(x, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

double Deg(double degrees) { return degrees * pi / 180.0; }

double Gauss(const Eigen::Vector3d& d, const Eigen::Vector3d& sigma) {
  return std::exp(-0.5 * d.cwiseQuotient(sigma).squaredNorm());
}

// Canonical positions of the anchors (mm; canonical_face.obj).
const Eigen::Vector3d kMouthCorner[2] = {{-24.6, -43.4, 42.8}, {24.6, -43.4, 42.8}};  // 61, 291
const Eigen::Vector3d kUpperLid[2] = {{-31.8, 29.6, 38.8}, {31.8, 29.6, 38.8}};       // 159, 386
const Eigen::Vector3d kCheek[2] = {{-43.9, -26.8, 36.4}, {43.9, -26.8, 36.4}};        // 207, 427
const Eigen::Vector3d kCheekBone[2] = {{-38.3, -15.4, 41.4}, {38.3, -15.4, 41.4}};    // 205, 425
constexpr double kLidGap = 6.7;       // upper (159) to lower (145) lid, mm
constexpr double kEyeHalfWidth = 14;  // corners 33 / 133 are 13 mm from the lid centre

void AddEvent(std::vector<double>* curve, int t0, int duration, double amplitude) {
  for (int t = std::max(0, t0); t < std::min<int>(curve->size(), t0 + duration); ++t) {
    const double s = std::sin(pi * (t - t0) / duration);
    (*curve)[t] += amplitude * s * s;
  }
}

}  // namespace

double Rng::Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Rng::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = Uniform(), u2 = Uniform();
  const double r = std::sqrt(-2.0 * std::log(1.0 - u1));
  spare_ = r * std::sin(2 * pi * u2);
  has_spare_ = true;
  return r * std::cos(2 * pi * u2);
}

uint64_t DeriveSeed(uint64_t seed, std::string_view label) {
  uint64_t h = 1469598103934665603ull;
  for (char c : label) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  uint64_t z = seed ^ h;
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

Eigen::Vector3d RbfField::Evaluate(const Eigen::Vector3d& x) const {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (const Bump& b : bumps) d += Gauss(x - b.centre, b.sigma) * b.displacement;
  return d;
}

RbfField RandomField(Rng& rng, int count, double amplitude) {
  RbfField field;
  for (int k = 0; k < count; ++k) {
    RbfField::Bump b;
    b.centre = {rng.Uniform(-60, 60), rng.Uniform(-80, 70), 40};
    const double s = rng.Uniform(15, 35);
    b.sigma = {s, s, 2 * s};
    b.displacement = amplitude * rng.Normal3();
    field.bumps.push_back(b);
  }
  return field;
}

Identity RandomIdentity(Rng& rng) {
  Identity id;
  for (int i = 0; i < 3; ++i) id.scale[i] = 1 + std::clamp(0.04 * rng.Normal(), -0.1, 0.1);
  id.field = RandomField(rng, 6, 3.0);
  return id;
}

Eigen::Vector3d ExpressionDisplacement(const Eigen::Vector3d& p, const ExpressionWeights& w) {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  if (w[kJawOpen] != 0) {
    const double ax = std::abs(p.x());
    const double line = -42.6 + 0.6 * std::max(0.0, ax - 24.0);
    const double blend = 2.0 + 0.4 * std::max(0.0, ax - 20.0);
    const double weight = SmoothStep((line - p.y()) / blend + 0.5);
    const Eigen::Vector3d hinge(0, -5, -30);
    const Eigen::Matrix3d rot =
        Eigen::AngleAxisd(Deg(16.0) * w[kJawOpen] * weight, Eigen::Vector3d::UnitX())
            .toRotationMatrix();
    d += rot * (p - hinge) + hinge - p;
  }
  for (int s = 0; s < 2; ++s) {
    const double out = s == 0 ? -1 : 1;  // away from the midline
    if (w[kSmile] != 0) {
      d += w[kSmile] * Gauss(p - kMouthCorner[s], {12, 12, 12}) * Eigen::Vector3d(7 * out, 5, -4);
      d += w[kSmile] * Gauss(p - kCheekBone[s], {15, 15, 15}) * Eigen::Vector3d(0, 3, 2);
    }
    if (w[kBlink] != 0) {
      const double dx = (p.x() - kUpperLid[s].x()) / kEyeHalfWidth;
      if (std::abs(dx) < 1) {
        const double window = std::pow(std::cos(0.5 * pi * dx), 2);
        const double dy = p.y() - kUpperLid[s].y(), dz = p.z() - kUpperLid[s].z();
        const double g = std::exp(-0.5 * (dy * dy / 9.0 + dz * dz / 64.0));
        d.y() -= w[kBlink] * 0.97 * kLidGap * window * g;
      }
    }
    if (w[kCheekPuff] != 0) {
      d += w[kCheekPuff] * Gauss(p - kCheek[s], {16, 16, 16}) * Eigen::Vector3d(6 * out, 0, 3);
    }
  }
  return d;
}

Rigid3d HeadPose::WorldFromCanonical() const {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(Deg(yaw), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(Deg(pitch), Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(Deg(roll), Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix();
  Rigid3d pose;
  pose.rotation = R;
  pose.translation = kNeckPivot - R * kNeckPivot + translation;
  return pose;
}

std::vector<double> SmoothNoise(Rng& rng, int num_frames, double sigma, double period) {
  std::vector<double> out(num_frames, 0.0);
  const double amplitude = sigma * std::sqrt(2.0 / 4.0);
  for (int k = 0; k < 4; ++k) {
    const double T = rng.Uniform(period, 4 * period), phase = rng.Uniform(0, 2 * pi);
    for (int t = 0; t < num_frames; ++t) out[t] += amplitude * std::sin(2 * pi * t / T + phase);
  }
  return out;
}

SequenceScript MakeScript(const ScriptParams& params, Rng& rng) {
  const int n = params.num_frames;
  std::array<std::vector<double>, 4> curves;
  for (auto& c : curves) c.assign(n, 0.0);
  for (int e = 0; e < 4; ++e) {
    if (e == kBlink) continue;
    if (e == params.emphasis) {
      for (int k = 0; k < 2; ++k) {
        const int d = static_cast<int>(rng.Uniform(24, 45));
        const int t0 = static_cast<int>(rng.Uniform(k * n / 2.0 - d / 3.0, (k + 1) * n / 2.0 - d));
        AddEvent(&curves[e], t0, d, rng.Uniform(0.7, 1.0));
      }
    } else if (rng.Uniform() < 0.5) {
      const int d = static_cast<int>(rng.Uniform(20, 40));
      AddEvent(&curves[e], static_cast<int>(rng.Uniform(-d / 2.0, n - d / 2.0)), d,
               rng.Uniform(0.2, 0.5));
    }
  }
  for (int t = static_cast<int>(rng.Uniform(5, 40)); t < n;
       t += static_cast<int>(rng.Uniform(45, 100))) {
    AddEvent(&curves[kBlink], t, 8, 1.0);
  }

  auto oscillation = [&](double amplitude) {
    const double T1 = rng.Uniform(60, 150), T2 = rng.Uniform(60, 150);
    const double p1 = rng.Uniform(0, 2 * pi), p2 = rng.Uniform(0, 2 * pi);
    std::vector<double> v(n);
    for (int t = 0; t < n; ++t) {
      v[t] = amplitude * (std::sin(2 * pi * t / T1 + p1) + 0.3 * std::sin(2 * pi * t / T2 + p2));
    }
    return v;
  };
  const std::vector<double> yaw = oscillation(params.yaw_amplitude), pitch = oscillation(7),
                            roll = oscillation(4), tx = oscillation(6), ty = oscillation(6),
                            tz = oscillation(6);
  SequenceScript script;
  for (int t = 0; t < n; ++t) {
    ExpressionWeights w;
    for (int e = 0; e < 4; ++e) w[e] = std::min(curves[e][t], 1.1);
    script.weights.push_back(w);
    HeadPose pose;
    pose.yaw = yaw[t];
    pose.pitch = pitch[t];
    pose.roll = roll[t];
    pose.translation = {tx[t], ty[t], tz[t]};
    script.poses.push_back(pose);
  }
  if (params.extreme_yaw != 0) {
    std::vector<double> swing(n, 0.0);
    AddEvent(&swing, n / 2 - 18, 36, 1.0);
    for (int t = 0; t < n; ++t) script.poses[t].yaw += params.extreme_yaw * swing[t];
  }
  return script;
}

}  // namespace ssme::synthetic
