// ssme_topology: topology descriptors (protocol 5.14) for new mesh topologies, by transferring the
// labels of a reference mesh (regions/topology_transfer.h) onto one neutral mesh of the topology.
//
//   ssme_topology transfer --mesh NEUTRAL.obj|.ply|vert_mean.bin [--triangles TRACKED.obj]
//                 [--keypoints i0,...,i6] --name NAME --out DESCRIPTOR.json [--write-triangles]
//                 [--reference-mesh REF.obj --reference-topology REF.json]
//   ssme_topology reference --out REF.obj
//
// The default reference is the synthetic GT face (synthetic/face_model.h) with the labels of
// regions/synthetic_gt.json; `reference` writes its mesh (e.g. to look up vertex ids). A .bin mesh
// (Multiface vert_mean.bin: float32 V x 3) takes its triangles from --triangles (any tracked mesh
// of the topology), and its descriptor lists them. Exit codes as ssme_eval: 0 success, 2 usage
// error, 3 invalid input (a bad file, a degenerate mesh, wrong keypoint ids), 1 internal error.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/dataset_json.h"
#include "io/file_io.h"
#include "io/mesh_io.h"
#include "regions/topology_transfer.h"
#include "synthetic/face_model.h"

namespace ssme {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool IsBin(const std::string& path) {
  return Lower(std::filesystem::path(path).extension().string()) == ".bin";
}

TriangleMesh ReferenceMesh(const synthetic::FaceModel& model) {
  TriangleMesh mesh;
  for (const Eigen::Vector3d& p : model.rest) mesh.vertices.push_back(p.cast<float>());
  mesh.triangles = model.triangles;
  return mesh;
}

// The target: a mesh file, or a .bin's vertices with the triangles of --triangles.
TriangleMesh ReadTarget(const std::string& mesh_path, const std::string& triangles_path) {
  TriangleMesh mesh;
  if (IsBin(mesh_path)) {
    if (triangles_path.empty()) {
      throw UsageError(fmt::format(
          "{}: a .bin mesh has no triangles: give --triangles with a mesh of the same topology "
          "(e.g. any tracked .obj)",
          mesh_path));
    }
    mesh.vertices = ReadMultifaceBin(mesh_path, std::nullopt);
  } else {
    mesh = ReadMesh(mesh_path);
  }
  if (!triangles_path.empty()) {
    const TriangleMesh with_triangles = ReadMesh(triangles_path);
    if (with_triangles.NumVertices() != mesh.NumVertices()) {
      throw InputError(fmt::format("{}: {} vertices, but {} has {}: not the same topology",
                                   triangles_path, with_triangles.NumVertices(), mesh_path,
                                   mesh.NumVertices()));
    }
    mesh.triangles = with_triangles.triangles;
    if (mesh.triangles.empty()) {
      throw InputError(fmt::format("{}: the mesh has no triangles", triangles_path));
    }
  } else if (mesh.triangles.empty()) {
    throw InputError(fmt::format(
        "{}: the mesh has no triangles; give --triangles with a mesh of the same topology",
        mesh_path));
  }
  return mesh;
}

void PrintReport(const TransferReport& r, const Topology& topology) {
  const Sim3d& T = r.target_from_reference;
  const double angle =
      std::acos(std::clamp((T.rotation.trace() - 1) / 2, -1.0, 1.0)) * 180 / 3.14159265358979;
  if (r.automatic) {
    fmt::print("alignment: automatic, best of {} starts, {} ICP iterations\n", r.alignment_starts,
               r.alignment_iterations);
  } else {
    fmt::print("alignment: 7 keypoints + ICP, {} ICP iterations, keypoint RMS {:.4g}\n",
               r.alignment_iterations, r.keypoint_rms);
  }
  fmt::print(
      "  reference -> target: scale {:.6g}, rotation {:.2f} deg, translation ({:.4g}, "
      "{:.4g}, {:.4g}); surface RMS {:.4g}\n",
      T.scale, angle, T.translation.x(), T.translation.y(), T.translation.z(), r.alignment_rms);
  fmt::print(
      "non-rigid ICP: {} graph nodes, {} stiffness steps, {} solves, surface RMS {:.4g}, "
      "{:.1f}% of the reference matched\n",
      r.nicp_nodes, r.nicp_steps, r.nicp_solves, r.registration_rms, 100 * r.nicp_inlier_fraction);
  fmt::print(
      "regions ({} of {} target vertices labelled; none farther than {:.4g} from the deformed "
      "reference):\n",
      topology.num_vertices - r.unlabelled_vertices, topology.num_vertices, r.label_distance);
  for (size_t i = 0; i < r.region_names.size(); ++i) {
    fmt::print("  {:<8} {:>8} vertices{}\n", r.region_names[i], r.region_sizes[i],
               r.region_sizes[i] ? "" : " (the target does not cover it: left out)");
  }
  // The vertex of largest weight of each carried keypoint: what --keypoints would take.
  std::string nearest;
  for (const SurfacePoint& p : r.projected_keypoints) {
    const auto k = std::max_element(p.bary.begin(), p.bary.end()) - p.bary.begin();
    nearest += fmt::format("{}{}", nearest.empty() ? "" : ",", p.vertices[k]);
  }
  fmt::print(
      "keypoints7: {}; the reference's, carried by the registration, are nearest to the "
      "vertices {}\n",
      r.automatic ? "triangle + barycentric points" : "the given vertices", nearest);
}

int Transfer(const std::string& mesh_path, const std::string& triangles_path,
             const std::vector<uint32_t>& keypoints, const std::string& name,
             const std::string& out, bool write_triangles, const std::string& reference_mesh,
             const std::string& reference_topology) {
  if (!keypoints.empty() && keypoints.size() != static_cast<size_t>(kNumKeypoints)) {
    throw UsageError(
        fmt::format("--keypoints: {} ids given, 7 needed (NoW order: right-eye "
                    "outer, right-eye inner, left-eye inner, left-eye outer, "
                    "subnasale, right mouth corner, left mouth corner)",
                    keypoints.size()));
  }
  if (reference_mesh.empty() != reference_topology.empty()) {
    throw UsageError("--reference-mesh and --reference-topology go together");
  }
  const auto start = std::chrono::steady_clock::now();
  TriangleMesh reference;
  Topology reference_labels;
  if (reference_mesh.empty()) {
    const synthetic::FaceModel model = synthetic::BuildGtModel();
    reference = ReferenceMesh(model);
    reference_labels = model.topology;
    reference_labels.triangles.reset();
  } else {
    reference = ReadMesh(reference_mesh);
    reference_labels = ReadTopologyJson(reference_topology);
    if (reference_labels.num_vertices != reference.NumVertices()) {
      throw InputError(fmt::format("{}: num_vertices {}, but {} has {} vertices",
                                   reference_topology, reference_labels.num_vertices,
                                   reference_mesh, reference.NumVertices()));
    }
    if (reference_labels.keypoints7.empty()) {
      throw InputError(
          fmt::format("{}: no keypoints7, which the transfer needs", reference_topology));
    }
  }
  const TriangleMesh target = ReadTarget(mesh_path, triangles_path);
  fmt::print("{}: {} vertices, {} triangles; reference \"{}\": {} vertices, {} triangles\n",
             mesh_path, target.NumVertices(), target.NumTriangles(), reference_labels.name,
             reference.NumVertices(), reference.NumTriangles());

  TransferOptions options;
  options.target_keypoints = keypoints;
  options.name = name;
  options.write_triangles = write_triangles || IsBin(mesh_path);
  const TransferResult result =
      TransferTopology(reference, reference_labels, target, options, mesh_path);
  PrintReport(result.report, result.topology);

  const std::string text = TopologyJsonText(result.topology);
  // The descriptor must read back as valid protocol 5.14 before it replaces anything.
  ParseTopologyJson(nlohmann::ordered_json::parse(text), out);
  WriteFileAtomic(out, text);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("wrote {} (\"{}\", {} regions{}) in {:.1f} s\n", out, name,
             result.topology.region_names.size(),
             result.topology.triangles ? ", with triangles" : "", seconds);
  return 0;
}

}  // namespace

int RunSsmeTopology(int argc, char** argv) {
  CLI::App app{"Topology descriptors for new mesh topologies, by label transfer from a reference"};
  app.require_subcommand(1);
  CLI::App* transfer =
      app.add_subcommand("transfer", "write a descriptor for the topology of a neutral mesh");
  std::string mesh, triangles, name, out, reference_mesh, reference_topology;
  std::vector<uint32_t> keypoints;
  bool write_triangles = false;
  transfer->add_option("--mesh", mesh, "a neutral mesh of the topology: .obj, .ply or .bin")
      ->required();
  transfer->add_option("--triangles", triangles,
                       "a mesh of the same topology whose triangles to use (needed for .bin)");
  transfer
      ->add_option("--keypoints", keypoints,
                   "7 vertex ids of the mesh in NoW order, comma-separated (default: automatic)")
      ->delimiter(',');
  transfer->add_option("--name", name, "the descriptor's name")->required();
  transfer->add_option("--out", out, "the descriptor file to write")->required();
  transfer->add_flag("--write-triangles", write_triangles,
                     "list the mesh's triangles in the descriptor (always for .bin)");
  transfer->add_option("--reference-mesh", reference_mesh,
                       "another labelled reference mesh (default: the synthetic GT face)");
  transfer->add_option("--reference-topology", reference_topology,
                       "the descriptor of --reference-mesh (regions and keypoints7)");
  CLI::App* reference = app.add_subcommand("reference", "write the default reference mesh");
  std::string reference_out;
  reference->add_option("--out", reference_out, "the .obj or .ply to write")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    if (name.empty() && transfer->parsed()) throw UsageError("--name must not be empty");
    if (transfer->parsed()) {
      return Transfer(mesh, triangles, keypoints, name, out, write_triangles, reference_mesh,
                      reference_topology);
    }
    const synthetic::FaceModel model = synthetic::BuildGtModel();
    const std::string extension = Lower(std::filesystem::path(reference_out).extension().string());
    if (extension == ".obj") {
      WriteObj(reference_out, ReferenceMesh(model));
    } else if (extension == ".ply") {
      WritePly(reference_out, ReferenceMesh(model));
    } else {
      throw UsageError(fmt::format("--out {}: .obj or .ply expected", reference_out));
    }
    fmt::print("wrote {} (\"{}\": {} vertices; its labels are regions/{}.json)\n", reference_out,
               model.topology.name, model.rest.size(), model.topology.name);
    return 0;
  } catch (const UsageError& e) {
    fmt::print(stderr, "ssme_topology: {}\n", PrintableMessage(e.what()));
    return 2;
  } catch (const InputError& e) {
    fmt::print(stderr, "ssme_topology: {}\n", PrintableMessage(e.what()));
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "ssme_topology: internal error: {}\n", PrintableMessage(e.what()));
    return 1;
  }
}

}  // namespace ssme

int main(int argc, char** argv) { return ssme::RunSsmeTopology(argc, argv); }
