#pragma once

// The GT mesh of an error-map frame as the figures show it (protocol 2.11): a shaded render on the
// sample grid of the map and the bounding box of the GT's face pixels, the part of the map a
// reader compares. Numbers only: encoding the render as a PNG is io/'s (io/error_export.h).
//   shade(p) = 0.2 + 0.8 |n(p) . d(p)|  where the sample ray of p hits the GT (protocol 2.1),
//              n the hit's normal interpolated from the area-weighted vertex normals and d the
//              ray's unit direction, both in the mesh's frame (a headlight: the camera lights what
//              it sees, so a surface facing it is brightest); NaN where the ray misses.
//   face box:  the half-open box [a0, a1) x [b0, b1) of the samples whose hit is labelled with a
//              region of `box_regions` by the rule of protocol 2.4 (the vertex of the hit triangle
//              with the largest weight); empty when no sample is.

#include <cstdint>
#include <vector>

#include "core/sequence.h"
#include "metrics/raycast.h"

namespace ssme {

struct GtRender {
  int width = 0, height = 0;  // the sample grid's cols x rows
  std::vector<float> shade;   // row-major, in [0.2, 1], NaN where the ray misses
  SampleRect face_box;
};

// `vertex_regions`: per GT vertex its region bit mask (Topology::VertexRegionMasks); `box_regions`
// the bits whose pixels make the box. Throws InputError when the sizes disagree.
GtRender RenderGt(const MeshFrame& frame, const std::vector<Triangle>& triangles,
                  const std::vector<uint32_t>& vertex_regions, uint32_t box_regions,
                  const SampleGrid& grid, int num_threads);

}  // namespace ssme
