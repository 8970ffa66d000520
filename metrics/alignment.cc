#include "metrics/alignment.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

#include "core/error.h"

namespace ssme {

Sim3d Sim3d::Inverse() const {
  Sim3d inverse;
  inverse.scale = 1.0 / scale;
  inverse.rotation = rotation.transpose();
  inverse.translation = -(inverse.rotation * translation) / scale;
  return inverse;
}

Sim3d Sim3d::operator*(const Sim3d& other) const {
  Sim3d composed;
  composed.scale = scale * other.scale;
  composed.rotation = rotation * other.rotation;
  composed.translation = scale * (rotation * other.translation) + translation;
  return composed;
}

namespace {

// Singular values (descending) of the centred point matrix, up to the common factor sqrt(n):
// the square roots of the covariance eigenvalues.
Eigen::Vector3d SpreadSingularValues(const Eigen::Matrix3d& covariance) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance);
  return svd.singularValues().cwiseMax(0).cwiseSqrt();
}

bool IsDegenerate(const Eigen::Vector3d& singular_values) {
  return !(singular_values[0] > 0) || singular_values[1] < kDegenerateRatio * singular_values[0];
}

}  // namespace

AlignmentFit EstimateSimilarity(const std::vector<Eigen::Vector3d>& source,
                                const std::vector<Eigen::Vector3d>& target, bool with_scale,
                                const std::string& context) {
  if (source.size() != target.size()) {
    throw InputError(fmt::format("{}: {} source points but {} target points", context,
                                 source.size(), target.size()));
  }
  const size_t n = source.size();
  if (n < 3) {
    throw InputError(fmt::format("{}: {} point pairs, at least 3 are needed", context, n));
  }
  Eigen::Vector3d mean_x = Eigen::Vector3d::Zero(), mean_y = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    if (!source[i].allFinite() || !target[i].allFinite()) {
      throw InputError(fmt::format("{}: point pair {} is not finite", context, i));
    }
    mean_x += source[i];
    mean_y += target[i];
  }
  mean_x /= static_cast<double>(n);
  mean_y /= static_cast<double>(n);
  Eigen::Matrix3d cov_x = Eigen::Matrix3d::Zero(), cov_y = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = source[i] - mean_x, y = target[i] - mean_y;
    cov_x.noalias() += x * x.transpose();
    cov_y.noalias() += y * y.transpose();
    cross.noalias() += y * x.transpose();
  }
  cov_x /= static_cast<double>(n);
  cov_y /= static_cast<double>(n);
  cross /= static_cast<double>(n);

  const char* which[] = {"source", "target"};
  const Eigen::Matrix3d* covs[] = {&cov_x, &cov_y};
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector3d sv = SpreadSingularValues(*covs[k]);
    if (IsDegenerate(sv)) {
      throw InputError(fmt::format(
          "{}: the {} points are coincident or collinear (singular values of the centred set "
          "{:.6g}, {:.6g}, {:.6g}); the rotation is undetermined",
          context, which[k], sv[0], sv[1], sv[2]));
    }
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  if (IsDegenerate(d)) {
    throw InputError(fmt::format(
        "{}: the cross-covariance of the point pairs has rank < 2 (singular values {:.6g}, {:.6g}, "
        "{:.6g}); the rotation is undetermined",
        context, d[0], d[1], d[2]));
  }
  const double var_x = cov_x.trace(), var_y = cov_y.trace();
  const bool mirrored = svd.matrixU().determinant() * svd.matrixV().determinant() < 0;
  Eigen::Vector3d signs(1, 1, mirrored ? -1 : 1);
  const double trace_ds = d.dot(signs);
  if (mirrored) {
    const double excess = with_scale ? 4 * d[2] * (d[0] + d[1]) / var_x : 4 * d[2];
    if (excess > kReflectionExcess * var_y) {
      throw InputError(fmt::format(
          "{}: the points are only matched by a reflection (mirror image): the best rotation "
          "leaves a mean squared residual larger than the mirror's by {:.6g} = {:.3g} of the "
          "target variance (limit {})",
          context, excess, excess / var_y, kReflectionExcess));
    }
  }
  AlignmentFit fit;
  Sim3d& t = fit.target_from_source;
  t.rotation = svd.matrixU() * signs.asDiagonal() * svd.matrixV().transpose();
  t.scale = with_scale ? trace_ds / var_x : 1.0;
  if (!(t.scale > 0)) {
    throw InputError(fmt::format("{}: the fitted scale {:.6g} is not positive", context, t.scale));
  }
  t.translation = mean_y - t.scale * (t.rotation * mean_x);
  fit.mean_squared_residual =
      with_scale ? var_y - trace_ds * trace_ds / var_x : var_x + var_y - 2 * trace_ds;
  fit.mean_squared_residual = std::max(0.0, fit.mean_squared_residual);
  return fit;
}

}  // namespace ssme
