#include "synthetic/multiface_tree.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "io/krt.h"
#include "io/mesh_io.h"
#include "io/png_io.h"
#include "synthetic/face_model.h"
#include "synthetic/motion.h"
#include "synthetic/rig.h"

namespace ssme::synthetic {
namespace {

namespace fs = std::filesystem;

void WriteBytes(const std::string& path, const void* data, size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw InputError(fmt::format("{}: cannot write", path));
}

void WriteText(const std::string& path, const std::string& text) {
  WriteBytes(path, text.data(), text.size());
}

// 3 rows "R_r0 R_r1 R_r2 t_r", shortest round-trip numbers (as Multiface's files, without a 4th
// row).
std::string TransformText(const Rigid3d& pose) {
  std::string text;
  for (int r = 0; r < 3; ++r) {
    text += fmt::format("{} {} {} {}\n", pose.rotation(r, 0), pose.rotation(r, 1),
                        pose.rotation(r, 2), pose.translation[r]);
  }
  return text;
}

}  // namespace

MultifaceTreeConfig MultifaceTreeConfigForSize(const std::string& size) {
  MultifaceTreeConfig c;
  c.size = size;
  if (size == "tiny") {
    c.num_subjects = 1;
    c.segments_per_subject = 2;
    c.num_frames = 12;
    c.scale = 0.125;
  } else if (size == "demo") {
    c.num_subjects = 2;
    c.segments_per_subject = 2;
    c.num_frames = 30;
    c.scale = 0.25;
  } else if (size == "full") {
    c.num_subjects = 6;
    c.segments_per_subject = 5;
    c.num_frames = 90;
    c.scale = 1.0;
  } else {
    throw UsageError(fmt::format("unknown size \"{}\" (expected demo, full or tiny)", size));
  }
  return c;
}

std::string MultifaceSubjectName(int index) {
  return fmt::format("m--20240101--{:04d}--{}--GHS", index, 9000001 + index);
}

std::vector<std::string> MultifaceSegmentNames(int segments_per_subject) {
  static const char* kNames[3] = {"jaw_open", "smile", "cheek_puff"};
  std::vector<std::string> names;
  for (int k = 0; k < segments_per_subject; ++k) {
    names.push_back(fmt::format("E{:03d}_{}", k + 1, kNames[k % 3]));
  }
  return names;
}

std::vector<std::string> GenerateMultifaceTree(const MultifaceTreeConfig& config,
                                               const std::string& out_dir) {
  static const int kEmphasis[3] = {kJawOpen, kSmile, kCheekPuff};
  const FaceModel gt = BuildGtModel();
  const Rig rig = MultifaceRig(config.scale);
  const std::vector<std::string> segments = MultifaceSegmentNames(config.segments_per_subject);
  // One placeholder per camera (grey levels differ, sizes do not), written for every frame.
  std::vector<std::vector<uint8_t>> images;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    images.push_back(EncodeUniformPng(rig.width, rig.height, static_cast<uint8_t>(96 + 24 * c)));
  }
  std::vector<std::string> subjects;
  for (int s = 0; s < config.num_subjects; ++s) {
    const std::string subject = MultifaceSubjectName(s);
    const fs::path dir = fs::path(out_dir) / subject;
    fs::create_directories(dir);
    WriteKrt((dir / "KRT").string(), rig.cameras);
    Rng identity_rng(DeriveSeed(config.seed, fmt::format("multiface/identity/{}", s)));
    const Identity identity = RandomIdentity(identity_rng);
    std::string frame_list;
    // Multiface numbers frames per capture: segments follow each other, every third frame listed.
    int next_frame = 102;
    for (size_t k = 0; k < segments.size(); ++k) {
      const std::string& segment = segments[k];
      ScriptParams params;
      params.num_frames = config.num_frames;
      params.emphasis = kEmphasis[k % 3];
      params.yaw_amplitude = 12;
      Rng script_rng(DeriveSeed(config.seed, "multiface/script/" + subject + "/" + segment));
      const SequenceScript script = MakeScript(params, script_rng);
      const fs::path mesh_dir = dir / "tracked_mesh" / segment;
      fs::create_directories(mesh_dir);
      for (const KrtCamera& camera : rig.cameras) {
        fs::create_directories(dir / "images" / segment / camera.name);
      }
      for (int t = 0; t < config.num_frames; ++t) {
        const std::string frame = fmt::format("{:06d}", next_frame + 3 * t);
        frame_list += segment + " " + frame + "\n";
        TriangleMesh mesh;
        mesh.triangles = gt.triangles;
        mesh.vertices.reserve(gt.rest.size());
        for (const Eigen::Vector3d& p : gt.rest) {
          const Eigen::Vector3d head =
              identity.Apply(p) + ExpressionDisplacement(p, script.weights[t]);
          mesh.vertices.push_back(head.cast<float>());
        }
        const std::string base = (mesh_dir / frame).string();
        WriteObj(base + ".obj", mesh);
        WriteMultifaceBin(base + ".bin", mesh.vertices);
        WriteText(base + "_transform.txt", TransformText(script.poses[t].WorldFromCanonical()));
        for (size_t c = 0; c < rig.cameras.size(); ++c) {
          const fs::path image = dir / "images" / segment / rig.cameras[c].name / (frame + ".png");
          WriteBytes(image.string(), images[c].data(), images[c].size());
        }
      }
      next_frame += 3 * config.num_frames + 30;
    }
    WriteText((dir / "frame_list.txt").string(), frame_list);
    subjects.push_back(subject);
  }
  return subjects;
}

}  // namespace ssme::synthetic
