#include "metrics/alignment.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <random>

#include "core/error.h"

namespace ssme {
namespace {

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

// Seven face-like keypoints (mm), NoW order, not coplanar (the subnasale sticks out).
std::vector<Eigen::Vector3d> FaceKeypoints() {
  return {{-45, 35, -10}, {-15, 33, -2}, {15, 33, -2}, {45, 35, -10},
          {0, -15, 20},   {-25, -45, 0}, {25, -45, 0}};
}

double MeanSquaredResidual(const Sim3d& t, const std::vector<Eigen::Vector3d>& x,
                           const std::vector<Eigen::Vector3d>& y) {
  double sum = 0;
  for (size_t i = 0; i < x.size(); ++i) sum += (y[i] - t * x[i]).squaredNorm();
  return sum / x.size();
}

TEST_CASE("Sim3d inverse and composition") {
  std::mt19937 rng(1);
  Sim3d a{1.7, RandomRotation(rng), {1, -2, 3}}, b{0.4, RandomRotation(rng), {-5, 0.5, 2}};
  const Eigen::Vector3d x(0.3, -0.7, 2.5);
  CHECK((a.Inverse() * (a * x) - x).norm() < 1e-12);
  CHECK(((a * b) * x - a * (b * x)).norm() < 1e-12);
}

TEST_CASE("similarity and rigid fits recover known transforms exactly") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Sim3d truth{std::uniform_real_distribution<double>(0.1, 10)(rng), RandomRotation(rng),
                      Eigen::Vector3d::Random() * 100};
    std::vector<Eigen::Vector3d> x = FaceKeypoints(), y;
    for (auto& p : x) y.push_back(truth * p);
    const AlignmentFit fit = EstimateSimilarity(x, y, true, "test");
    CHECK(std::abs(fit.target_from_source.scale - truth.scale) < 1e-10 * truth.scale);
    CHECK((fit.target_from_source.rotation - truth.rotation).norm() < 1e-10);
    CHECK((fit.target_from_source.translation - truth.translation).norm() < 1e-8);
    // e = var_y - tr^2 / var_x cancels: zero up to rounding of var_y (~1e5 here).
    CHECK(fit.mean_squared_residual < 1e-8 * truth.scale * truth.scale * 2200);

    // Rigid: scale stays 1 and the rotation is still exact for a scaled copy centred at 0.
    std::vector<Eigen::Vector3d> yr;
    for (auto& p : x) yr.push_back(truth.rotation * p + truth.translation);
    const AlignmentFit rigid = EstimateSimilarity(x, yr, false, "test");
    CHECK(rigid.target_from_source.scale == 1.0);
    CHECK((rigid.target_from_source.rotation - truth.rotation).norm() < 1e-10);
    CHECK((rigid.target_from_source.translation - truth.translation).norm() < 1e-8);
  }
}

TEST_CASE("the reported residual is the residual of the returned transform; det R = +1") {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 2);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Eigen::Vector3d> x = FaceKeypoints(), y;
    const Eigen::Matrix3d r = RandomRotation(rng);
    for (auto& p : x)
      y.push_back(1.3 * (r * p) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    for (bool scale : {true, false}) {
      const AlignmentFit fit = EstimateSimilarity(x, y, scale, "test");
      CHECK(fit.target_from_source.rotation.determinant() == Approx(1.0).margin(1e-12));
      CHECK(fit.mean_squared_residual ==
            Approx(MeanSquaredResidual(fit.target_from_source, x, y)).epsilon(1e-9));
      // Optimality: perturbing the rotation slightly never lowers the residual.
      Sim3d perturbed = fit.target_from_source;
      perturbed.rotation =
          Eigen::AngleAxisd(1e-3, Eigen::Vector3d::UnitY()).toRotationMatrix() * perturbed.rotation;
      CHECK(MeanSquaredResidual(perturbed, x, y) > fit.mean_squared_residual);
    }
  }
}

TEST_CASE("collinear and coincident keypoints are rejected naming the context") {
  std::vector<Eigen::Vector3d> line, same, good = FaceKeypoints();
  for (int i = 0; i < 7; ++i) {
    line.push_back(Eigen::Vector3d(1, 2, 3) * i + Eigen::Vector3d(5, 0, 0));
    same.push_back({4, 4, 4});
  }
  REQUIRE_THROWS_WITH(
      EstimateSimilarity(line, good, true, "frame 000042: keypoint alignment"),
      Catch::Contains("frame 000042: keypoint alignment") && Catch::Contains("collinear"));
  REQUIRE_THROWS_AS(EstimateSimilarity(good, line, false, "f"), InputError);
  REQUIRE_THROWS_WITH(EstimateSimilarity(same, good, true, "frame 7"),
                      Catch::Contains("frame 7") && Catch::Contains("coincident"));
  REQUIRE_THROWS_AS(EstimateSimilarity(good, same, true, "f"), InputError);
  // Too few pairs and mismatched sizes.
  REQUIRE_THROWS_AS(EstimateSimilarity({good[0], good[1]}, {good[0], good[1]}, true, "f"),
                    InputError);
  REQUIRE_THROWS_AS(EstimateSimilarity(good, line, true, "f"), InputError);
}

TEST_CASE("a precomputed target gives bitwise the same fit, and the same rejections") {
  std::mt19937 rng(23);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Eigen::Vector3d> x, y;
    const Eigen::Matrix3d r = RandomRotation(rng);
    for (int i = 0; i < 40 + trial; ++i) {
      x.push_back(Eigen::Vector3d(30 * n(rng), 40 * n(rng), 10 * n(rng)) +
                  Eigen::Vector3d(0, 0, 500));
      y.push_back(1.1 * (r * x.back()) + Eigen::Vector3d(5, -3, 2) +
                  0.5 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
    const SimilarityTarget target(y, "ICP");
    for (bool with_scale : {true, false}) {
      const AlignmentFit a = EstimateSimilarity(x, y, with_scale, "f");
      const AlignmentFit b = EstimateSimilarity(x, target, with_scale, "f");
      CHECK(a.target_from_source.scale == b.target_from_source.scale);
      CHECK((a.target_from_source.rotation - b.target_from_source.rotation).cwiseAbs().maxCoeff() ==
            0);
      CHECK((a.target_from_source.translation - b.target_from_source.translation)
                .cwiseAbs()
                .maxCoeff() == 0);
      CHECK(a.mean_squared_residual == b.mean_squared_residual);
    }
  }
  std::vector<Eigen::Vector3d> line, good = FaceKeypoints();
  for (int i = 0; i < 7; ++i) line.push_back(Eigen::Vector3d(1, 2, 3) * i);
  REQUIRE_THROWS_WITH(SimilarityTarget(line, "frame 3: ICP"),
                      Catch::Contains("frame 3: ICP") && Catch::Contains("collinear"));
  REQUIRE_THROWS_AS(SimilarityTarget({good[0], good[1]}, "f"), InputError);
  const SimilarityTarget target(good, "f");
  REQUIRE_THROWS_WITH(EstimateSimilarity(line, target, true, "frame 3: ICP iteration 4"),
                      Catch::Contains("iteration 4") && Catch::Contains("source"));
  REQUIRE_THROWS_AS(EstimateSimilarity({good[0], good[1], good[2]}, target, true, "f"), InputError);
  std::vector<Eigen::Vector3d> bad = good;
  bad[5].x() = NAN;
  REQUIRE_THROWS_WITH(EstimateSimilarity(bad, target, true, "f"),
                      Catch::Contains("point pair 5 is not finite"));
}

TEST_CASE("a mirrored keypoint set is rejected, near-coplanar sign noise is not") {
  const std::vector<Eigen::Vector3d> x = FaceKeypoints();
  std::vector<Eigen::Vector3d> mirrored;
  for (auto& p : x) mirrored.push_back(Eigen::Vector3d(-p.x(), p.y(), p.z()) * 1.1);
  for (bool scale : {true, false}) {
    REQUIRE_THROWS_WITH(EstimateSimilarity(x, mirrored, scale, "frame 000003: keypoints"),
                        Catch::Contains("frame 000003") && Catch::Contains("reflection"));
  }
  // Nearly coplanar: depth spread 0.05 mm against ~35 mm in-plane spread. A mirror in depth
  // flips det(U V^T) but explains nothing: accepted, with a proper rotation.
  std::vector<Eigen::Vector3d> flat, flat_mirror;
  for (auto& p : x) {
    flat.push_back({p.x(), p.y(), 0.01 * p.z() / 4});
    flat_mirror.push_back({p.x(), p.y(), -0.01 * p.z() / 4});
  }
  for (bool scale : {true, false}) {
    const AlignmentFit fit = EstimateSimilarity(flat, flat_mirror, scale, "f");
    CHECK(fit.target_from_source.rotation.determinant() == Approx(1.0).margin(1e-12));
    CHECK(fit.mean_squared_residual < 4e-3);  // 4 d3 = 4 var_z = 2.2e-3 (rigid)
  }
  // The threshold itself, on the 8 corners (+-3, +-2, +-c) mirrored in z: cov = diag(9, 4, c^2),
  // d = (9, 4, c^2), det(U V^T) = -1. Rigid excess 4 c^2, similarity 4 c^2 * 13 / (13 + c^2),
  // limit 0.01 (13 + c^2): the rule flips at c = 0.1805 (rigid) / 0.1806 (similarity).
  for (double c : {0.17, 0.19}) {
    std::vector<Eigen::Vector3d> box, box_mirror;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d p(i & 1 ? 3 : -3, i & 2 ? 2 : -2, i & 4 ? c : -c);
      box.push_back(p);
      box_mirror.push_back({p.x(), p.y(), -p.z()});
    }
    for (bool scale : {true, false}) {
      if (c < 0.18) {
        const AlignmentFit fit = EstimateSimilarity(box, box_mirror, scale, "f");
        CHECK(fit.target_from_source.rotation.determinant() == Approx(1.0).margin(1e-12));
        // The best proper fit turns the smallest axis: residual 4 c^2 (rigid).
        if (!scale) CHECK(fit.mean_squared_residual == Approx(4 * c * c).epsilon(1e-9));
      } else {
        CHECK_THROWS_AS(EstimateSimilarity(box, box_mirror, scale, "f"), InputError);
      }
    }
  }
}

}  // namespace
}  // namespace ssme
