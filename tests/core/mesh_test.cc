#include "core/mesh.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"
#include "core/topology.h"

namespace ssme {
namespace {

TEST_CASE("ValidateMesh rejects non-finite vertices and bad indices", "[mesh]") {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}};
  CHECK_NOTHROW(ValidateMesh(mesh, "m.obj"));
  mesh.triangles = {{0, 1, 3}};
  CHECK_THROWS_WITH(ValidateMesh(mesh, "m.obj"), Catch::Contains("m.obj") &&
                                                      Catch::Contains("vertex 3"));
  mesh.triangles = {{0, 1, 2}};
  mesh.vertices[1].y() = NAN;
  CHECK_THROWS_WITH(ValidateMesh(mesh, "m.obj"), Catch::Contains("vertex 1 is not finite"));
}

TEST_CASE("region masks set one bit per region", "[topology]") {
  Topology topo;
  topo.num_vertices = 4;
  topo.region_names = {"face", "eyes"};
  topo.region_vertices = {{0, 1, 2, 3}, {2}};
  const auto masks = topo.VertexRegionMasks();
  CHECK(masks == std::vector<uint32_t>{1, 1, 3, 1});
  CHECK(topo.RegionIndex("eyes") == 1);
  CHECK(topo.RegionIndex("ears") == -1);
}

}  // namespace
}  // namespace ssme
