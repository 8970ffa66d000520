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

namespace {

// Throws if the (source or target) covariance is that of coincident or collinear points.
void CheckSpread(const Eigen::Matrix3d& covariance, const char* which, const std::string& context) {
  const Eigen::Vector3d sv = SpreadSingularValues(covariance);
  if (IsDegenerate(sv)) {
    throw InputError(fmt::format(
        "{}: the {} points are coincident or collinear (singular values of the centred set "
        "{:.6g}, {:.6g}, {:.6g}); the rotation is undetermined",
        context, which, sv[0], sv[1], sv[2]));
  }
}

// Sum of the product of the point's coordinates into the upper triangle s[0..5] of a
// symmetric 3x3 matrix.
void AddUpper(const Eigen::Vector3d& v, double* s) {
  s[0] += v[0] * v[0];
  s[1] += v[0] * v[1];
  s[2] += v[0] * v[2];
  s[3] += v[1] * v[1];
  s[4] += v[1] * v[2];
  s[5] += v[2] * v[2];
}

Eigen::Matrix3d Symmetric(const double* s, size_t n) {
  Eigen::Matrix3d m;
  m << s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5];
  return m / static_cast<double>(n);
}

// The mean of the points; InputError naming the first non-finite one ("point pair" for a fit).
Eigen::Vector3d FiniteMean(const std::vector<Eigen::Vector3d>& points, const char* what,
                           const std::string& context) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : points) sum += x;
  if (!sum.allFinite()) {
    for (size_t i = 0; i < points.size(); ++i) {
      if (!points[i].allFinite()) {
        throw InputError(fmt::format("{}: {} {} is not finite", context, what, i));
      }
    }
    throw InputError(
        fmt::format("{}: the point coordinates are too large (their sum overflows)", context));
  }
  return sum / static_cast<double>(points.size());
}

// The fit from the moments (cross = mean (y - ȳ)(x - x̄)^T), after the spread checks.
AlignmentFit Solve(const Eigen::Vector3d& mean_x, const Eigen::Matrix3d& cov_x,
                   const Eigen::Vector3d& mean_y, const Eigen::Matrix3d& cov_y,
                   const Eigen::Matrix3d& cross, bool with_scale, const std::string& context) {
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
  const Eigen::Vector3d mean_x = FiniteMean(source, "point pair", context);
  const Eigen::Vector3d mean_y = FiniteMean(target, "point pair", context);
  // Sums of x x^T, y y^T (upper triangles: symmetric) and y x^T, entry by entry in point order.
  double sxx[6] = {0, 0, 0, 0, 0, 0}, syy[6] = {0, 0, 0, 0, 0, 0};
  double syx[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = source[i] - mean_x, y = target[i] - mean_y;
    AddUpper(x, sxx);
    AddUpper(y, syy);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) syx[3 * r + c] += y[r] * x[c];
    }
  }
  const Eigen::Matrix3d cov_x = Symmetric(sxx, n), cov_y = Symmetric(syy, n);
  CheckSpread(cov_x, "source", context);
  CheckSpread(cov_y, "target", context);
  Eigen::Matrix3d cross;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) cross(r, c) = syx[3 * r + c] / static_cast<double>(n);
  }
  return Solve(mean_x, cov_x, mean_y, cov_y, cross, with_scale, context);
}

SimilarityTarget::SimilarityTarget(const std::vector<Eigen::Vector3d>& points,
                                   const std::string& context) {
  if (points.size() < 3) {
    throw InputError(
        fmt::format("{}: {} target points, at least 3 are needed", context, points.size()));
  }
  mean_ = FiniteMean(points, "target point", context);
  double syy[6] = {0, 0, 0, 0, 0, 0};
  centred_.reserve(points.size());
  for (const Eigen::Vector3d& y : points) {
    centred_.push_back(y - mean_);
    AddUpper(centred_.back(), syy);
  }
  covariance_ = Symmetric(syy, points.size());
  CheckSpread(covariance_, "target", context);
}

AlignmentFit EstimateSimilarity(const std::vector<Eigen::Vector3d>& source,
                                const SimilarityTarget& target, bool with_scale,
                                const std::string& context) {
  const size_t n = source.size();
  if (n != target.centred_.size()) {
    throw InputError(fmt::format("{}: {} source points but {} target points", context, n,
                                 target.centred_.size()));
  }
  const Eigen::Vector3d mean_x = FiniteMean(source, "point pair", context);
  double sxx[6] = {0, 0, 0, 0, 0, 0};
  double syx[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = source[i] - mean_x;
    const Eigen::Vector3d& y = target.centred_[i];
    AddUpper(x, sxx);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) syx[3 * r + c] += y[r] * x[c];
    }
  }
  const Eigen::Matrix3d cov_x = Symmetric(sxx, n);
  CheckSpread(cov_x, "source", context);
  Eigen::Matrix3d cross;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) cross(r, c) = syx[3 * r + c] / static_cast<double>(n);
  }
  return Solve(mean_x, cov_x, target.mean_, target.covariance_, cross, with_scale, context);
}

}  // namespace ssme
