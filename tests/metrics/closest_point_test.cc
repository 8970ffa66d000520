#include "metrics/closest_point.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <thread>

#include "core/error.h"

namespace ssme {
namespace {

using V = Eigen::Vector3d;

void CheckTriangle(const V& p, const V& expected_point, const V& expected_bary,
                   TriangleRegion expected_region) {
  const V a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  const TrianglePoint q = ClosestPointOnTriangle(p, a, b, c);
  CHECK(q.region == expected_region);
  CHECK((q.point - expected_point).norm() < 1e-15);
  CHECK((q.bary - expected_bary).norm() < 1e-15);
  CHECK((q.bary[0] * a + q.bary[1] * b + q.bary[2] * c - q.point).norm() < 1e-15);
}

TEST_CASE("point-triangle: each Voronoi region") {
  CheckTriangle({-1, -1, 0.5}, {0, 0, 0}, {1, 0, 0}, TriangleRegion::kVertexA);
  CheckTriangle({2, -0.5, 1}, {1, 0, 0}, {0, 1, 0}, TriangleRegion::kVertexB);
  CheckTriangle({-0.5, 2, 0}, {0, 1, 0}, {0, 0, 1}, TriangleRegion::kVertexC);
  CheckTriangle({0.25, -1, 2}, {0.25, 0, 0}, {0.75, 0.25, 0}, TriangleRegion::kEdgeAB);
  CheckTriangle({-1, 0.375, 0}, {0, 0.375, 0}, {0.625, 0, 0.375}, TriangleRegion::kEdgeCA);
  CheckTriangle({1, 1, 0.5}, {0.5, 0.5, 0}, {0, 0.5, 0.5}, TriangleRegion::kEdgeBC);
  CheckTriangle({0.25, 0.125, -4}, {0.25, 0.125, 0}, {0.625, 0.25, 0.125}, TriangleRegion::kFace);
}

TEST_CASE("point-triangle: degenerate triangles") {
  // Collinear: the closest point of the segment hull.
  TrianglePoint q = ClosestPointOnTriangle({1.5, 1, 0}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0});
  CHECK((q.point - V(1.5, 0, 0)).norm() < 1e-15);
  CHECK(
      (q.bary[0] * V(0, 0, 0) + q.bary[1] * V(1, 0, 0) + q.bary[2] * V(2, 0, 0) - q.point).norm() <
      1e-15);
  CHECK(q.bary.minCoeff() >= 0);
  CHECK(q.bary.sum() == Approx(1.0));
  // Beyond the ends.
  q = ClosestPointOnTriangle({3, 1, 0}, {0, 0, 0}, {2, 0, 0}, {1, 0, 0});
  CHECK((q.point - V(2, 0, 0)).norm() < 1e-15);
  // Two coincident vertices, and all three.
  q = ClosestPointOnTriangle({0.5, 2, 0}, {0, 0, 0}, {0, 0, 0}, {1, 0, 0});
  CHECK((q.point - V(0.5, 0, 0)).norm() < 1e-15);
  q = ClosestPointOnTriangle({3, 4, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1});
  CHECK((q.point - V(1, 1, 1)).norm() == 0);
  CHECK(q.bary.sum() == Approx(1.0));
  CHECK(std::isfinite(q.bary.sum()));
}

TEST_CASE("point-triangle agrees with a dense barycentric search on random triangles") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 300; ++trial) {
    const V a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    const V p = 2 * V(u(rng), u(rng), u(rng));
    const TrianglePoint q = ClosestPointOnTriangle(p, a, b, c);
    REQUIRE(q.bary.minCoeff() >= -1e-12);
    REQUIRE(q.bary.sum() == Approx(1.0).margin(1e-12));
    REQUIRE((q.bary[0] * a + q.bary[1] * b + q.bary[2] * c - q.point).norm() < 1e-12);
    const double d = (p - q.point).norm();
    const int n = 300;
    double best = INFINITY;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const V x = a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n);
        best = std::min(best, (p - x).norm());
      }
    }
    const double h = std::max({(b - a).norm(), (c - a).norm()}) / n;
    CHECK(d <= best + 1e-12);  // never worse than any triangle point
    CHECK(d >= best - 2 * h);  // and the grid cannot beat it by more than its spacing
  }
}

// A UV sphere of radius r, with a zero-area sliver and an unused far vertex appended.
void Sphere(double r, int rings, int segments, std::vector<V>* v, std::vector<Triangle>* t) {
  v->push_back({0, 0, r});
  for (int i = 1; i < rings; ++i) {
    const double th = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * M_PI * j / segments;
      v->push_back(r * V(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
    }
  }
  v->push_back({0, 0, -r});
  const uint32_t south = v->size() - 1;
  auto ring = [&](int i, int j) { return uint32_t(1 + (i - 1) * segments + (j % segments)); };
  for (int j = 0; j < segments; ++j) t->push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      t->push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      t->push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  for (int j = 0; j < segments; ++j)
    t->push_back({south, ring(rings - 1, j + 1), ring(rings - 1, j)});
}

ClosestPoint BruteForce(const std::vector<V>& v, const std::vector<Triangle>& t, const V& p) {
  ClosestPoint best;
  best.distance = INFINITY;
  for (uint32_t f = 0; f < t.size(); ++f) {
    const TrianglePoint q = ClosestPointOnTriangle(p, v[t[f][0]], v[t[f][1]], v[t[f][2]]);
    const double d = (p - q.point).norm();
    if (d < best.distance) {
      best.distance = d;
      best.point = q.point;
      best.triangle = f;
      best.bary = q.bary;
    }
  }
  return best;
}

TEST_CASE("mesh closest point equals brute force, with and without hints, in parallel") {
  std::vector<V> v;
  std::vector<Triangle> t;
  Sphere(50, 20, 30, &v, &t);
  // A degenerate (collinear) triangle standing out of the sphere at the +x pole, and an unused
  // vertex that must not seed the search radius.
  const uint32_t base = v.size();
  v.push_back({60, 0, 0});
  v.push_back({70, 0, 0});
  v.push_back({80, 0, 0});
  v.push_back({0, 0, 1000});
  t.push_back({base, base + 1, base + 2});
  const ClosestPointIndex index(v, t);

  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<V> queries;
  for (int i = 0; i < 400; ++i) {
    const double scale = i < 100 ? 40 : i < 300 ? 55 : 500;  // inside, near, far
    queries.push_back(scale * V(u(rng), u(rng), u(rng)));
  }
  queries.push_back({75, 3, 0});   // closest to the sliver: distance 3
  queries.push_back({0, 0, 900});  // the unused vertex is nearer than the surface
  std::vector<ClosestPoint> parallel(queries.size());
  {
    std::vector<std::thread> threads;
    for (int k = 0; k < 4; ++k) {
      threads.emplace_back([&, k] {
        for (size_t i = k; i < queries.size(); i += 4) parallel[i] = index.Query(queries[i]);
      });
    }
    for (auto& th : threads) th.join();
  }
  for (size_t i = 0; i < queries.size(); ++i) {
    const ClosestPoint expected = BruteForce(v, t, queries[i]);
    const ClosestPoint got = index.Query(queries[i]);
    REQUIRE(got.distance == Approx(expected.distance).epsilon(1e-12).margin(1e-12));
    CHECK((got.point - expected.point).norm() < 1e-9);
    // The index computes each triangle's distance with quantities prepared at construction, the
    // brute force with ClosestPointOnTriangle: the two may round a tie between triangles (a
    // query nearest to a shared edge or vertex) differently in the last bit, and then pick
    // different tied triangles (seen with clang 14). Any other triangle is a wrong answer.
    if (got.triangle != expected.triangle) {
      const Triangle& g = t[got.triangle];
      const double tie =
          (queries[i] - ClosestPointOnTriangle(queries[i], v[g[0]], v[g[1]], v[g[2]]).point).norm();
      INFO("query " << i << ": triangle " << got.triangle << " instead of " << expected.triangle);
      CHECK(tie == Approx(expected.distance).epsilon(1e-12).margin(1e-12));
    }
    const Triangle& tri = t[got.triangle];
    CHECK((got.bary[0] * v[tri[0]] + got.bary[1] * v[tri[1]] + got.bary[2] * v[tri[2]] - got.point)
              .norm() < 1e-9);
    // A hint only seeds the radius: the same answer from any hint.
    const ClosestPoint hinted = index.Query(queries[i], uint32_t(i * 7 % t.size()));
    CHECK(hinted.triangle == got.triangle);
    CHECK(hinted.distance == got.distance);
    CHECK(parallel[i].triangle == got.triangle);
    CHECK(parallel[i].distance == got.distance);
  }
  CHECK(index.Query({75, 3, 0}).triangle == t.size() - 1);
  CHECK(index.Query({75, 3, 0}).distance == Approx(3.0).epsilon(1e-12));
  CHECK(index.Query({0, 0, 900}).distance == Approx(850.0).epsilon(1e-12));
}

TEST_CASE("a far-away vertex changes no answer near the surface (plain and cached queries)") {
  // A broken prediction: one vertex of a sphere 1e6 to 1e30 units away. The search radii must
  // stay local (protocol 3.6), and the answers must still be the exact closest points.
  for (const double far : {1e6, 1e15, 1e30}) {
    std::vector<V> v;
    std::vector<Triangle> t;
    Sphere(50, 16, 24, &v, &t);
    v.back() = V(far, 0.5 * far, -far);
    const ClosestPointIndex index(v, t);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<ClosestPointIndex::NearCache> caches(60);
    for (int pass = 0; pass < 3; ++pass) {  // the second and third pass hit the caches
      std::mt19937 drift(3);
      for (size_t i = 0; i < caches.size(); ++i) {
        const V q = 52 * V(u(rng), u(rng), u(rng)).normalized() +
                    V(u(drift), u(drift), u(drift)) * (0.01 * pass);
        const ClosestPoint expected = BruteForce(v, t, q);
        const ClosestPoint plain = index.Query(q);
        const ClosestPoint near = index.QueryNear(q, &caches[i]);
        INFO("far " << far << ", pass " << pass << ", query " << i);
        CHECK(plain.distance == Approx(expected.distance).epsilon(1e-9).margin(1e-9));
        CHECK(near.distance == plain.distance);
        CHECK(near.triangle == plain.triangle);
        // The cache ball stays the size of the surface, not of the far vertex.
        CHECK(caches[i].radius < 10);
      }
      rng.seed(11);
    }
  }
}

// Bitwise equality of two answers (same triangle, same point, weights and distance).
void CheckSameAnswer(const ClosestPoint& got, const ClosestPoint& expected) {
  CHECK(got.triangle == expected.triangle);
  CHECK(got.distance == expected.distance);
  CHECK((got.point - expected.point).cwiseAbs().maxCoeff() == 0);
  CHECK((got.bary - expected.bary).cwiseAbs().maxCoeff() == 0);
}

TEST_CASE("radius-seeded queries return the unseeded answer, bitwise, on random queries") {
  // A bumpy (non-convex) sphere far from the origin, like a prediction in camera coordinates.
  std::vector<V> v;
  std::vector<Triangle> t;
  Sphere(50, 24, 36, &v, &t);
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] *= 1 + 0.04 * std::sin(7.0 * i) + 0.02 * std::cos(3.1 * v[i].z());
    v[i] += V(30, -20, 500);
  }
  const ClosestPointIndex index(v, t);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<uint32_t> any_triangle(0, t.size() - 1);
  for (int i = 0; i < 600; ++i) {
    const double scale = i < 200 ? 45 : i < 500 ? 56 : 300;  // inside, near the surface, far
    const V p = V(30, -20, 500) + scale * V(u(rng), u(rng), u(rng));
    const ClosestPoint plain = index.Query(p);
    // Brute force with the index's rule: the smallest squared distance, ties to the smaller id
    // (two triangles sharing the closest edge point can differ in its last bit).
    uint32_t brute = 0;
    double brute_d2 = INFINITY;
    for (uint32_t f = 0; f < t.size(); ++f) {
      const double d2 =
          (p - ClosestPointOnTriangle(p, v[t[f][0]], v[t[f][1]], v[t[f][2]]).point).squaredNorm();
      if (d2 < brute_d2) {
        brute_d2 = d2;
        brute = f;
      }
    }
    REQUIRE(plain.triangle == brute);
    REQUIRE(plain.distance == std::sqrt(brute_d2));
    // The tightest seed (the answer's own distance: the radius equals the result), a random
    // one, and the cached ICP query of a point drifting away in steps of 1e-4 to 2 units.
    CheckSameAnswer(index.Query(p, plain.triangle), plain);
    CheckSameAnswer(index.Query(p, any_triangle(rng)), plain);
    ClosestPointIndex::NearCache cache;
    CheckSameAnswer(index.QueryNear(p, &cache), plain);
    V x = p;
    const V drift = V(u(rng), u(rng), u(rng)).normalized();
    for (int k = 0; k < 12; ++k) {
      const double step = k < 4 ? 1e-4 : k < 8 ? 0.05 : 2.0;
      x += step * (drift + 0.3 * V(u(rng), u(rng), u(rng)));
      CheckSameAnswer(index.QueryNear(x, &cache), index.Query(x));
    }
  }
}

TEST_CASE("point-to-surface, not point-to-vertex, on a coarse plane") {
  // Two triangles spanning [0, 100]^2 at z = 0.
  const std::vector<V> v = {{0, 0, 0}, {100, 0, 0}, {100, 100, 0}, {0, 100, 0}};
  const std::vector<Triangle> t = {{0, 1, 2}, {0, 2, 3}};
  const ClosestPointIndex index(v, t);
  for (const V& p : {V(37, 61, 0), V(50, 20, 0), V(10, 90, 0)}) {
    const ClosestPoint c = index.Query(p);
    CHECK(c.distance < 1e-12);
    CHECK((c.point - p).norm() < 1e-12);
  }
  CHECK(index.Query({30, 40, 2.5}).distance == Approx(2.5).epsilon(1e-14));
  CHECK(index.Query({-3, 50, 4}).distance == Approx(5.0).epsilon(1e-14));  // edge region
}

TEST_CASE("closest point index input errors") {
  REQUIRE_THROWS_AS(ClosestPointIndex({{0, 0, 0}}, {}), InputError);
  REQUIRE_THROWS_AS(ClosestPointIndex({{0, 0, 0}, {1, 0, 0}}, {{0, 1, 2}}), InputError);
  REQUIRE_THROWS_AS(ClosestPointIndex({{0, 0, 0}, {1, 0, 0}, {NAN, 0, 0}}, {{0, 1, 2}}),
                    InputError);
  const ClosestPointIndex index({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  REQUIRE_THROWS_AS(index.Query({NAN, 0, 0}), InputError);
}

}  // namespace
}  // namespace ssme
