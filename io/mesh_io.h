#pragma once

// Strict, fast mesh readers and writers. Every reader throws InputError with
// "<file>:<line>: <problem>" (or "<file>: byte <offset>: <problem>" for binary data) on malformed
// input: NaN/Inf coordinates, zero or out-of-range indices, truncated files, bad counts.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/mesh.h"

namespace ssme {

// Limits checked before allocating: a header or file announcing more is refused, so a
// corrupt count cannot exhaust memory. Multiface meshes have 7306 vertices.
inline constexpr uint64_t kMaxMeshVertices = 10'000'000;
inline constexpr uint64_t kMaxMeshFaces = 20'000'000;  // PLY faces; OBJ triangles after fanning
inline constexpr size_t kMaxMeshFileBytes = size_t{1} << 30;

// Wavefront OBJ: "v x y z" and "v x y z r g b" (all vertices or none coloured); "vt", "vn"
// (checked, then dropped); faces "a", "a/b", "a//c", "a/b/c" with 1-based or negative (relative)
// indices, which must refer to elements defined above the face; a polygon (v0, v1, ..., vn) is
// fanned into (v0, vk, vk+1); '#' comments; CRLF. Other statements (o, g, s, usemtl, mtllib, l, any
// word starting with a letter) are skipped. Coordinates are parsed straight to float (correctly
// rounded), so WriteObj -> ReadObj is bit-exact. A file without vertices is an error.
TriangleMesh ReadObj(const std::string& path);
TriangleMesh ParseObj(std::string_view text, const std::string& source_name);

// PLY: ascii and binary_little_endian (big-endian is refused); vertex x y z as float or double
// (double rounded to float), other vertex properties skipped; red/green/blue (all three) as
// colours: uchar c -> c / 255, float/double as written; face "vertex_indices"/"vertex_index" lists
// with integer counts and indices, fanned like OBJ polygons; other elements skipped. Data after the
// last element is an error. A PLY without a face element gives a mesh without triangles.
TriangleMesh ReadPly(const std::string& path);
TriangleMesh ParsePly(std::string_view data, const std::string& source_name);

// Multiface .bin: float32 little-endian, V x 3, no header. If expected_vertices is set the file
// size must match it exactly.
std::vector<Eigen::Vector3f> ReadMultifaceBin(const std::string& path,
                                              std::optional<uint32_t> expected_vertices);

// .obj or .ply by extension (case-insensitive); anything else is an InputError.
TriangleMesh ReadMesh(const std::string& path);

// Writers (used by the synthetic generator, exports and round-trip tests). Throw InputError when
// the file cannot be written. Numbers are written with enough digits to round-trip float exactly.
void WriteObj(const std::string& path, const TriangleMesh& mesh);
// Binary little-endian PLY: float x y z, uchar red green blue if the mesh has colours (quantised:
// round(255 c) of c clamped to [0, 1]), an optional per-vertex float property (e.g. "error"),
// faces as "list uchar int vertex_indices". The scalar vector must have one value per vertex.
void WritePly(const std::string& path, const TriangleMesh& mesh,
              const std::vector<float>* vertex_scalar = nullptr,
              const std::string& scalar_name = "error");
void WriteMultifaceBin(const std::string& path, const std::vector<Eigen::Vector3f>& vertices);

}  // namespace ssme
