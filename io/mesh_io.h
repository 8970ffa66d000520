#pragma once

// Strict, fast mesh readers and writers (issue 2.3). Every reader throws InputError with
// "<file>:<line>: <problem>" (or "<file>: byte <offset>: <problem>" for binary data) on malformed
// input: NaN/Inf coordinates, zero or out-of-range indices, truncated files, bad counts.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/mesh.h"

namespace ssme {

// Wavefront OBJ: "v x y z" and "v x y z r g b"; "vt", "vn" (ignored); faces "a", "a/b", "a//c",
// "a/b/c" with 1-based or negative indices; polygons fan-triangulated; '#' comments; CRLF.
// Other statements (o, g, s, usemtl, mtllib, l) are skipped.
TriangleMesh ReadObj(const std::string& path);
TriangleMesh ParseObj(std::string_view text, const std::string& source_name);

// PLY: ascii and binary_little_endian; vertex x y z as float or double (other vertex properties
// skipped, red/green/blue read as colours); face "vertex_indices"/"vertex_index" lists with
// uchar/ushort/int/uint counts and int/uint indices.
TriangleMesh ReadPly(const std::string& path);
TriangleMesh ParsePly(std::string_view data, const std::string& source_name);

// Multiface .bin: float32 little-endian, V x 3, no header. If expected_vertices is set the file
// size must match it exactly.
std::vector<Eigen::Vector3f> ReadMultifaceBin(const std::string& path,
                                              std::optional<uint32_t> expected_vertices);

// .obj or .ply by extension (case-insensitive); anything else is an InputError.
TriangleMesh ReadMesh(const std::string& path);

// Writers (used by the synthetic generator, exports and round-trip tests). Throw InputError when the
// file cannot be written. Numbers are written with enough digits to round-trip float exactly.
void WriteObj(const std::string& path, const TriangleMesh& mesh);
// Binary little-endian PLY; optional per-vertex scalar property (e.g. "error") written as float.
void WritePly(const std::string& path, const TriangleMesh& mesh,
              const std::vector<float>* vertex_scalar = nullptr,
              const std::string& scalar_name = "error");
void WriteMultifaceBin(const std::string& path, const std::vector<Eigen::Vector3f>& vertices);

// Reads a whole file into memory; InputError if it does not exist, is not a regular file, or is
// larger than max_bytes (guards against e.g. a 2 GB sparse file posing as a mesh).
std::string ReadFileToString(const std::string& path, size_t max_bytes = size_t{1} << 30);

}  // namespace ssme
