#pragma once

// Least-squares similarity and rigid transforms between corresponding point sets (Umeyama 1991),
// used by the CD protocol for the keypoint alignment and each ICP re-estimation
// (protocol 3.2, 3.3).
//
// Given pairs (x_i, y_i), i = 1..n, with means x̄, ȳ, variances σx² = mean |x_i - x̄|²,
// σy² = mean |y_i - ȳ|² and cross-covariance Σ = mean (y_i - ȳ)(x_i - x̄)^T = U D V^T
// (d1 >= d2 >= d3 >= 0), the transform y ≈ s R x + t minimising mean |y_i - (s R x_i + t)|² over
// proper rotations (det R = +1; never a reflection) is
//   S = diag(1, 1, det(U) det(V)),  R = U S V^T,
//   s = tr(D S) / σx²  (similarity)  or  s = 1  (rigid),  t = ȳ - s R x̄.
// Its mean squared residual is
//   similarity: e = σy² - tr(D S)² / σx²,      rigid: e = σx² + σy² - 2 tr(D S).
//
// Degeneracy rules (InputError naming the context, never a silent identity):
//   * fewer than 3 pairs;
//   * coincident or collinear points: for the source set, the target set and Σ, the second
//     singular value is below kDegenerateRatio = 1e-6 of the first (or the first is 0); the
//     rotation about the line is then undetermined;
//   * reflection-only fit: det(U) det(V) < 0 (the best orthogonal fit is a mirror) and the best
//     proper fit is worse than the mirror fit by more than kReflectionExcess = 1% of the target
//     variance: e_proper - e_mirror > 0.01 σy², where e_proper - e_mirror = 4 d3 (d1 + d2) / σx²
//     (similarity) or 4 d3 (rigid). Below that the sign of d3 is noise of nearly coplanar points
//     and the proper fit is accepted.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ssme {

// Similarity y = scale * R x + t with det R = +1 and scale > 0.
struct Sim3d {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return scale * (rotation * x) + translation;
  }
  // x = (R^T (y - t)) / scale.
  Sim3d Inverse() const;
  // (this ∘ other)(x) = this(other(x)).
  Sim3d operator*(const Sim3d& other) const;
};

inline constexpr double kDegenerateRatio = 1e-6;
inline constexpr double kReflectionExcess = 0.01;

struct AlignmentFit {
  Sim3d target_from_source;
  double mean_squared_residual = 0;  // e above, at the returned transform
};

// Fits target ≈ T(source) (see the header comment). with_scale = false gives the rigid fit.
// `context` (e.g. "frame 000102: keypoint alignment") prefixes every error message.
AlignmentFit EstimateSimilarity(const std::vector<Eigen::Vector3d>& source,
                                const std::vector<Eigen::Vector3d>& target, bool with_scale,
                                const std::string& context);

// The target side of many fits onto one target set (the ICP re-estimations onto the alignment
// set, protocol 3.3): its mean, centred points and covariance, computed once. Throws InputError
// (prefixed by `context`) for fewer than 3 points, a non-finite point or a degenerate spread.
class SimilarityTarget {
 public:
  SimilarityTarget(const std::vector<Eigen::Vector3d>& points, const std::string& context);

 private:
  friend AlignmentFit EstimateSimilarity(const std::vector<Eigen::Vector3d>& source,
                                         const SimilarityTarget& target, bool with_scale,
                                         const std::string& context);
  Eigen::Vector3d mean_;
  std::vector<Eigen::Vector3d> centred_;
  Eigen::Matrix3d covariance_;
};

// The same fit (bitwise the same result) as EstimateSimilarity(source, points, ...) with the
// points of `target`; only the source-side checks remain.
AlignmentFit EstimateSimilarity(const std::vector<Eigen::Vector3d>& source,
                                const SimilarityTarget& target, bool with_scale,
                                const std::string& context);

}  // namespace ssme
