// Reader timings: a Multiface-sized tracked mesh (7306 vertices, ~14.6k triangles)
// written as OBJ with "v", "vt" and "f a/b" lines (the layout of Multiface's tracked_mesh/*.obj),
// as binary PLY and as .bin; each read is timed over many runs and the median printed in ms.
// Target: ReadObj well under 5 ms.
//
//   bench_readers [--runs N] [--dir DIR]

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/mesh_io.h"

namespace {

using Clock = std::chrono::steady_clock;

// A torus grid of 26 x 281 = 7306 vertices (2 x 7306 = 14612 triangles) shaped like a head-sized
// surface in mm, so coordinates have Multiface-like magnitudes and digit counts.
constexpr int kRings = 26, kSegments = 281;

std::string MakeObj(std::vector<Eigen::Vector3f>* vertices, std::vector<ssme::Triangle>* tris) {
  fmt::memory_buffer out;
  auto it = std::back_inserter(out);
  fmt::format_to(it, "# Multiface-like tracked mesh, {} vertices\n", kRings * kSegments);
  for (int r = 0; r < kRings; ++r) {
    for (int s = 0; s < kSegments; ++s) {
      const double u = 2 * M_PI * s / kSegments, v = 2 * M_PI * r / kRings;
      const float x = static_cast<float>((110 + 25 * std::cos(v)) * std::cos(u) + 3.1);
      const float y = static_cast<float>((110 + 25 * std::cos(v)) * std::sin(u) - 20.7);
      const float z = static_cast<float>(25 * std::sin(v) + 1003.4);
      vertices->emplace_back(x, y, z);
      fmt::format_to(it, "v {} {} {}\n", x, y, z);
    }
  }
  for (int r = 0; r < kRings; ++r) {
    for (int s = 0; s < kSegments; ++s) {
      fmt::format_to(it, "vt {} {}\n", static_cast<float>(s) / kSegments,
                     static_cast<float>(r) / kRings);
    }
  }
  auto id = [](int r, int s) {
    return static_cast<uint32_t>((r % kRings) * kSegments + (s % kSegments));
  };
  for (int r = 0; r < kRings; ++r) {
    for (int s = 0; s < kSegments; ++s) {
      const uint32_t a = id(r, s), b = id(r, s + 1), c = id(r + 1, s + 1), d = id(r + 1, s);
      for (const ssme::Triangle& t : {ssme::Triangle{a, b, c}, ssme::Triangle{a, c, d}}) {
        tris->push_back(t);
        // Same index for v and vt, as the grid has one texture coordinate per vertex.
        fmt::format_to(it, "f {}/{} {}/{} {}/{}\n", t[0] + 1, t[0] + 1, t[1] + 1, t[1] + 1,
                       t[2] + 1, t[2] + 1);
      }
    }
  }
  return fmt::to_string(out);
}

template <typename F>
double MedianMs(int runs, F&& f) {
  std::vector<double> ms;
  f();  // warm the page cache and allocator
  for (int i = 0; i < runs; ++i) {
    const auto t0 = Clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "bench_readers: median read times of a Multiface-sized mesh as OBJ, binary PLY and .bin"};
  int runs = 100;
  std::string dir_name = (std::filesystem::temp_directory_path() / "ssme_bench_readers").string();
  app.add_option("--runs", runs, "timed reads per format")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--dir", dir_name, "folder for the mesh files")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const std::filesystem::path dir(dir_name);
  try {
    std::filesystem::create_directories(dir);
    std::vector<Eigen::Vector3f> vertices;
    ssme::TriangleMesh mesh;
    const std::string obj_text = MakeObj(&vertices, &mesh.triangles);
    mesh.vertices = vertices;
    const std::string obj = (dir / "mesh.obj").string();
    const std::string ply = (dir / "mesh.ply").string();
    const std::string bin = (dir / "mesh.bin").string();
    std::ofstream(obj, std::ios::binary) << obj_text;
    ssme::WritePly(ply, mesh);
    ssme::WriteMultifaceBin(bin, vertices);

    // Sanity: every reader returns the mesh that was written.
    const ssme::TriangleMesh from_obj = ssme::ReadObj(obj);
    const ssme::TriangleMesh from_ply = ssme::ReadPly(ply);
    if (from_obj.vertices != vertices || from_obj.triangles != mesh.triangles ||
        from_ply.vertices != vertices || from_ply.triangles != mesh.triangles ||
        ssme::ReadMultifaceBin(bin, static_cast<uint32_t>(vertices.size())) != vertices) {
      fmt::print(stderr, "bench_readers: a reader returned a different mesh\n");
      return 1;
    }

    fmt::print("mesh: {} vertices, {} triangles; OBJ {} bytes, PLY {} bytes, .bin {} bytes\n",
               vertices.size(), mesh.triangles.size(), obj_text.size(),
               std::filesystem::file_size(ply), std::filesystem::file_size(bin));
    fmt::print("median of {} runs:\n", runs);
    const double t_obj = MedianMs(runs, [&] { (void)ssme::ReadObj(obj); });
    const double t_parse = MedianMs(runs, [&] { (void)ssme::ParseObj(obj_text, obj); });
    const double t_ply = MedianMs(runs, [&] { (void)ssme::ReadPly(ply); });
    const double t_bin = MedianMs(runs, [&] { (void)ssme::ReadMultifaceBin(bin, std::nullopt); });
    const double t_wobj = MedianMs(runs, [&] { ssme::WriteObj((dir / "w.obj").string(), mesh); });
    fmt::print("  ReadObj            {:8.3f} ms   (target < 5 ms)\n", t_obj);
    fmt::print("  ParseObj (memory)  {:8.3f} ms\n", t_parse);
    fmt::print("  ReadPly (binary)   {:8.3f} ms\n", t_ply);
    fmt::print("  ReadMultifaceBin   {:8.3f} ms\n", t_bin);
    fmt::print("  WriteObj           {:8.3f} ms\n", t_wobj);
    for (const std::string& f : {obj, ply, bin, (dir / "w.obj").string()}) {
      std::filesystem::remove(f);
    }
  } catch (const ssme::InputError& e) {
    fmt::print(stderr, "bench_readers: {}\n", e.what());
    return 3;
  }
  return 0;
}
