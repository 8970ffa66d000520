// validate_topology: checks a topology descriptor (protocol 5), optionally against a mesh of that
// topology, and prints every problem found.
//
//   validate_topology DESCRIPTOR.json [--mesh MESH.obj|.ply|.bin]
//
// Errors (exit 3): the descriptor does not parse or violates protocol 5 (ReadTopologyJson), the
// mesh's vertex count differs from num_vertices, triangle indices out of range, degenerate
// keypoints7 (two keypoints at the same point on the mesh). Warnings (exit 0): a default region
// (face, eyes, nose, mouth, ears) missing or empty, duplicate ids in a region, no keypoints7,
// keypoints whose geometry contradicts the NoW order (inner eye corners wider apart than the outer
// ones, mouth corners closer than 20% of the outer eye distance), region vertices no triangle uses.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "io/dataset_json.h"
#include "io/mesh_io.h"

namespace {

struct Report {
  int errors = 0, warnings = 0;
  void Error(const std::string& message) {
    ++errors;
    fmt::print("error: {}\n", message);
  }
  void Warning(const std::string& message) {
    ++warnings;
    fmt::print("warning: {}\n", message);
  }
};

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

namespace ssme {

int RunValidateTopology(int argc, char** argv) {
  CLI::App app{"Checks a topology descriptor (protocol 5), optionally against a mesh."};
  std::string descriptor, mesh_path;
  app.add_option("descriptor", descriptor, "topology descriptor JSON")->required();
  app.add_option("--mesh", mesh_path, "a mesh of this topology (.obj, .ply or Multiface .bin)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  Report report;
  ssme::Topology topology;
  try {
    topology = ssme::ReadTopologyJson(descriptor);
  } catch (const ssme::InputError& e) {
    report.Error(e.what());
    return 3;
  }
  fmt::print("{}: \"{}\", {} vertices, {} regions, {} keypoints{}\n", descriptor, topology.name,
             topology.num_vertices, topology.region_names.size(), topology.keypoints7.size(),
             topology.triangles ? fmt::format(", {} triangles", topology.triangles->size()) : "");
  for (const char* region : {"face", "eyes", "nose", "mouth", "ears"}) {
    const int r = topology.RegionIndex(region);
    if (r < 0) {
      report.Warning(
          fmt::format("region \"{}\" is not declared: SSME and CD report null for it", region));
    } else if (topology.region_vertices[r].empty()) {
      report.Warning(fmt::format("region \"{}\" is empty", region));
    }
  }
  for (size_t r = 0; r < topology.region_names.size(); ++r) {
    std::set<uint32_t> unique(topology.region_vertices[r].begin(),
                              topology.region_vertices[r].end());
    if (unique.size() != topology.region_vertices[r].size()) {
      report.Warning(fmt::format("region \"{}\" lists {} vertex ids more than once",
                                 topology.region_names[r],
                                 topology.region_vertices[r].size() - unique.size()));
    }
  }
  if (topology.keypoints7.empty()) {
    report.Warning("no keypoints7: CD (protocol 3) cannot align this topology");
  }

  if (!mesh_path.empty()) {
    ssme::TriangleMesh mesh;
    try {
      if (Lower(std::filesystem::path(mesh_path).extension().string()) == ".bin") {
        mesh.vertices = ssme::ReadMultifaceBin(mesh_path, std::nullopt);
        if (topology.triangles) mesh.triangles = *topology.triangles;
      } else {
        mesh = ssme::ReadMesh(mesh_path);
      }
    } catch (const ssme::InputError& e) {
      report.Error(e.what());
      return 3;
    }
    if (mesh.NumVertices() != topology.num_vertices) {
      report.Error(fmt::format("{}: {} vertices, the descriptor says num_vertices = {}", mesh_path,
                               mesh.NumVertices(), topology.num_vertices));
    } else {
      try {
        ssme::ValidateMesh(mesh, mesh_path);
      } catch (const ssme::InputError& e) {
        report.Error(e.what());
      }
      if (topology.triangles && !mesh.triangles.empty() && *topology.triangles != mesh.triangles) {
        report.Warning(
            fmt::format("{}: its triangles differ from the descriptor's \"triangles\"", mesh_path));
      }
      std::vector<bool> used(mesh.NumVertices(), false);
      for (const auto& t : mesh.triangles) {
        for (uint32_t v : t) {
          if (v < used.size()) used[v] = true;
        }
      }
      for (size_t r = 0; r < topology.region_names.size() && !mesh.triangles.empty(); ++r) {
        size_t unused = 0;
        for (uint32_t v : topology.region_vertices[r]) unused += !used[v];
        if (unused) {
          report.Warning(fmt::format("region \"{}\": {} vertices are in no triangle",
                                     topology.region_names[r], unused));
        }
      }
      if (topology.keypoints7.size() == ssme::kNumKeypoints) {
        std::vector<Eigen::Vector3d> k;
        for (const auto& p : topology.keypoints7) k.push_back(p.Evaluate(mesh.vertices));
        for (int a = 0; a < ssme::kNumKeypoints; ++a) {
          for (int b = a + 1; b < ssme::kNumKeypoints; ++b) {
            if ((k[a] - k[b]).norm() <= 1e-9 * (1 + k[a].norm())) {
              report.Error(fmt::format("keypoints {} and {} coincide on {}", a, b, mesh_path));
            }
          }
        }
        const double outer = (k[0] - k[3]).norm(), inner = (k[1] - k[2]).norm();
        if (inner >= outer) {
          report.Warning(fmt::format(
              "inner eye corners (keypoints 1, 2) are {:.4g} apart, the outer ones (0, 3) {:.4g}: "
              "not in NoW order (right-eye outer, right-eye inner, left-eye inner, left-eye outer, "
              "subnasale, right mouth corner, left mouth corner)?",
              inner, outer));
        }
        if ((k[5] - k[6]).norm() < 0.2 * outer) {
          report.Warning("mouth corners (keypoints 5, 6) nearly coincide: not in NoW order?");
        }
        fmt::print("keypoints on {}: outer eye distance {:.6g}, mouth width {:.6g}\n", mesh_path,
                   outer, (k[5] - k[6]).norm());
      }
    }
  }
  fmt::print("{} error(s), {} warning(s)\n", report.errors, report.warnings);
  return report.errors ? 3 : 0;
}

}  // namespace ssme

int main(int argc, char** argv) { return ssme::RunValidateTopology(argc, argv); }
