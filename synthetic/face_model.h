#pragma once

// The three topologies of the synthetic set, built deterministically from the MediaPipe canonical
// face model (synthetic/README.md):
//   synthetic_gt          Multiface-density GT: the canonical mesh with the 18 triangles spanning
//                         the inner lips removed (an open mouth), two rounds of Loop subdivision
//                         (468 -> 1830 -> 7221 vertices), plus two ear flaps (231 vertices each).
//   synthetic_bfm_like    the 468 canonical vertices (mouth open, 880 triangles), no ears.
//   synthetic_flame_like  one round of Loop subdivision, then a 1-to-3 split of every triangle at
//                         its centroid, plus coarser ear flaps (120 vertices each).
// Every topology is a set of rest points in the canonical frame (canonical_face.h: mm, x to the
// subject's left, y up, z out of the face) with its triangles, regions and NoW keypoints. The
// motion (motion.h) is a function of the rest point, so every topology of a subject deforms
// consistently and the predictions differ from the GT only by the trackers' error models.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/topology.h"

namespace ssme::synthetic {

struct FaceModel {
  // name, num_vertices, regions (face, eyes, nose, mouth[, ears]), keypoints7; `triangles` set
  // only for the GT (its frames are Multiface .bin files, which carry none; protocol 5).
  Topology topology;
  std::vector<Eigen::Vector3d> rest;  // canonical frame, mm
  std::vector<Triangle> triangles;
};

// Canonical vertex ids of the NoW keypoints (protocol 3.1 order; "right" is the subject's right, at
// negative x): right-eye outer 33, right-eye inner 133, left-eye inner 362, left-eye outer 263,
// subnasale 2 (the sharpest bend of the midline profile between columella and philtrum; 164 lies
// 4 mm lower on the philtrum), right mouth corner 61, left mouth corner 291.
inline constexpr std::array<uint32_t, 7> kKeypointVertices = {33, 133, 362, 263, 2, 61, 291};

// The canonical mesh as loaded from canonical_face.h (468 vertices, all 898 triangles).
TriangleMesh CanonicalMesh();

FaceModel BuildGtModel();
FaceModel BuildBfmLikeModel();
FaceModel BuildFlameLikeModel();

// One Loop subdivision step (Loop 1987; boundary edges use the cubic B-spline rule: even
// boundary vertex 3/4 v + 1/8 (b0 + b1), odd boundary vertex 1/2 (a + b); interior odd vertex
// 3/8 (a + b) + 1/8 (c + d); interior even vertex (1 - n beta) v + beta sum, beta = 3/16 for
// n = 3, else 3/(8n)). Vertex i < V keeps its index; edge vertices follow in the order of first
// use (triangle by triangle, edges ab, bc, ca). `parents` receives, per new vertex, its parent
// vertices (one for even vertices, the edge's two for odd ones).
void LoopSubdivide(const std::vector<Eigen::Vector3d>& vertices,
                   const std::vector<Triangle>& triangles,
                   std::vector<Eigen::Vector3d>* out_vertices, std::vector<Triangle>* out_triangles,
                   std::vector<std::vector<uint32_t>>* parents);

// A point of the ear flap of `side` (-1: the subject's right, at negative x; +1: left) at
// parameters u in [0, 1] (bottom to top) and v in [0, 1] (root to rim), in the canonical frame.
Eigen::Vector3d EarPoint(int side, double u, double v);

}  // namespace ssme::synthetic
