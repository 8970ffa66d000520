#pragma once

// The shared fixture of the prediction adapter tests: an in-memory GT sequence and one predicted
// geometry, written in every adapter's native conventions.
//
// Pinhole family: world vertices X_t (mm) seen by the prediction camera C_p (GT pixels). Written as
//   perspective (full and half resolution), mpt (metres, crop with padding, 512 resize) and hrn
//   (BFM-like space Y = R0 (lambda Rz^T (R X + t) - t0), tform = K_crop Rz^T K^-1, so that HRN's
//   fixed camera sees exactly C_p's image).
// Orthographic family: screen coordinates s = A V + b of vertices V_t (A a scaled rotation).
// Written
//   as screen (each y_flip) and ortho_crop (prescale 1 and 0.25), with FLAME-like X obtained by
//   inverting protocol 5's projection per vertex.

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <memory>

#include "adapters/prediction.h"
#include "adapters/test_util.h"

namespace ssme::test {

inline constexpr int kWidth = 640, kHeight = 480, kFrames = 6;

inline std::string FrameName(int t) { return fmt::format("{:06d}", t); }

inline Topology MakeTopology(const FaceSurface& face) {
  Topology topology;
  topology.name = "grid";
  topology.num_vertices = static_cast<uint32_t>(face.vertices.size());
  topology.region_names = {"face"};
  topology.region_vertices.emplace_back();
  for (uint32_t i = 0; i < topology.num_vertices; ++i) topology.region_vertices[0].push_back(i);
  for (uint32_t k : face.keypoints) {
    SurfacePoint p;
    p.vertices = {k, k, k};
    topology.keypoints7.push_back(p);
  }
  return topology;
}

inline PinholeCamera GtCamera() {
  PinholeCamera c;
  c.fx = c.fy = 800;
  c.cx = 320;
  c.cy = 240;
  c.cam_from_world.translation = {0, 0, 600};
  return c;
}

inline PinholeCamera PredCamera() {
  PinholeCamera c;
  c.fx = c.fy = 780;
  c.cx = 318.25;
  c.cy = 243.5;
  c.cam_from_world.rotation =
      Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 1, -0.3).normalized()).toRotationMatrix();
  c.cam_from_world.translation = {3, -2, 610};
  return c;
}

struct Fixture {
  FaceSurface face = MakeFaceSurface(21);
  GtDataset gt;
  std::vector<std::vector<Eigen::Vector3f>> world;           // X_t, pinhole family
  std::vector<std::vector<Eigen::Vector3d>> screen;          // (u, v, d) truth, orthographic family
  std::vector<std::vector<Eigen::Vector3f>> ortho_vertices;  // V_t
  Eigen::Matrix3d ortho_a;
  Eigen::Vector3d ortho_b;
  std::string root;

  explicit Fixture(const std::string& name) {
    root = ScratchDir(name);
    gt.dir = root + "/gt";
    gt.definition.name = "fixture";
    gt.definition.width = kWidth;
    gt.definition.height = kHeight;
    gt.topology = MakeTopology(face);
    GtSequence seq;
    seq.definition.id = "seq";
    seq.camera = GtCamera();
    std::vector<std::optional<MeshFrame>> gt_frames;
    ortho_a =
        1.3 * Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 0.5, 0).normalized()).toRotationMatrix();
    ortho_b = {322, 236, 0};
    for (int t = 0; t < kFrames; ++t) {
      seq.definition.frames.push_back(FrameName(t));
      MeshFrame g;
      g.camera = seq.camera;
      std::vector<Eigen::Vector3f> x, v;
      std::vector<Eigen::Vector3d> s;
      const Eigen::Matrix3d rot =
          Eigen::AngleAxisd(0.02 * t, Eigen::Vector3d::UnitY()).toRotationMatrix();
      for (size_t i = 0; i < face.vertices.size(); ++i) {
        const Eigen::Vector3d p = face.vertices[i].cast<double>();
        g.vertices.push_back((p + Eigen::Vector3d(2 * t, t, 0)).cast<float>());
        const Eigen::Vector3d bump(0, 0, 3 * std::sin(0.05 * p.x()) * std::cos(0.04 * p.y()));
        const Eigen::Vector3d q = rot * (p + bump) + Eigen::Vector3d(1.5 * t, -t, 0.5 * t);
        x.push_back(q.cast<float>());
        v.push_back(q.cast<float>());
        s.push_back(ortho_a * q + ortho_b);
      }
      gt_frames.push_back(g);
      world.push_back(x);
      ortho_vertices.push_back(v);
      screen.push_back(s);
    }
    seq.source =
        std::make_shared<InMemoryFrameSource>(face.triangles, gt_frames, seq.definition.frames);
    gt.definition.sequences.push_back(seq.definition);
    gt.sequences.push_back(seq);
  }

  // Expected pixel of vertex i at frame t (the truth both families are checked against).
  Eigen::Vector2d PinholePixel(int t, size_t i) const {
    Eigen::Vector2d p;
    PredCamera().Project(world[t][i].cast<double>(), &p);
    return p;
  }

  std::string MethodDir(const std::string& name, const std::string& adapter,
                        const std::string& options, int topology_vertices = -1) const {
    const std::string dir = root + "/pred/" + name;
    // These tests exercise the checks as errors; the default "warn" mode is tested on its own.
    std::string all_options = options;
    if (options.find("sanity_check") == std::string::npos) {
      all_options = options.empty() ? "\"sanity_check\": \"error\""
                                    : options + ", \"sanity_check\": \"error\"";
    }
    WriteText(dir + "/method.json",
              fmt::format("{{\"name\": \"{}\", \"adapter\": \"{}\", \"topology\": \"topo.json\", "
                          "\"category\": \"single-image\", \"options\": {{{}}}}}",
                          name, adapter, all_options));
    WriteText(
        dir + "/topo.json",
        TopologyJson("pred_grid", topology_vertices < 0 ? face.vertices.size() : topology_vertices,
                     face.keypoints));
    return dir;
  }

  void WriteMeshes(const std::string& dir, const std::vector<std::vector<Eigen::Vector3f>>& frames,
                   bool ply = false) const {
    for (int t = 0; t < kFrames; ++t) {
      const std::string path = dir + "/seq/meshes/" + FrameName(t) + (ply ? ".ply" : ".obj");
      if (!ply) {
        WriteObjText(path, frames[t], face.triangles);
        continue;
      }
      std::string text = fmt::format(
          "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty "
          "float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
          frames[t].size(), face.triangles.size());
      for (const auto& v : frames[t])
        text += fmt::format("{:.9g} {:.9g} {:.9g}\n", v.x(), v.y(), v.z());
      for (const auto& f : face.triangles) text += fmt::format("3 {} {} {}\n", f[0], f[1], f[2]);
      WriteText(path, text);
    }
  }

  static std::string CameraJson(const Eigen::Matrix3d& k, const Rigid3d& pose) {
    return fmt::format("{{\"K\": {}, \"R\": {}, \"t\": {}, \"dist\": [0, 0, 0, 0, 0]}}",
                       MatrixJson(k), MatrixJson(pose.rotation), VectorJson(pose.translation));
  }

  // perspective, full resolution, one camera.
  std::string WritePerspective(const std::string& name, const std::string& options = "") const {
    const std::string dir = MethodDir(name, "perspective", options);
    WriteMeshes(dir, world);
    const PinholeCamera c = PredCamera();
    WriteText(dir + "/seq/cameras.json",
              fmt::format("{{\"image_size\": [{}, {}], \"camera\": {}}}", kWidth, kHeight,
                          CameraJson(c.K(), c.cam_from_world)));
    return dir;
  }

  // perspective at half resolution, per-frame cameras, PLY meshes. `skip` drops a frame's camera.
  std::string WritePerspectiveHalf(const std::string& name, int skip = -1) const {
    const std::string dir = MethodDir(name, "perspective", "");
    WriteMeshes(dir, world, /*ply=*/true);
    const PinholeCamera c = PredCamera();
    Eigen::Matrix3d k = c.K();
    // u_p = (u + 0.5) W_p / W - 0.5 with W_p / W = 1/2.
    k(0, 0) /= 2;
    k(1, 1) /= 2;
    k(0, 2) = (c.cx + 0.5) / 2 - 0.5;
    k(1, 2) = (c.cy + 0.5) / 2 - 0.5;
    std::string frames;
    for (int t = 0; t < kFrames; ++t) {
      if (t == skip) continue;
      frames += fmt::format("{}\"{}\": {}", frames.empty() ? "" : ", ", FrameName(t),
                            CameraJson(k, c.cam_from_world));
    }
    WriteText(dir + "/seq/cameras.json",
              fmt::format("{{\"image_size\": [{}, {}], \"frames\": {{{}}}}}", kWidth / 2,
                          kHeight / 2, frames));
    return dir;
  }

  // mpt: metres, square crop (x0 = -20: 20 px of padding), processed 512 x 512.
  std::string WriteMpt(const std::string& name,
                       const std::string& options = "\"units_to_mm\": 1000", int skip = -1) const {
    const std::string dir = MethodDir(name, "mpt", options);
    std::vector<std::vector<Eigen::Vector3f>> metres = world;
    for (auto& frame : metres) {
      for (auto& v : frame) v /= 1000;
    }
    WriteMeshes(dir, metres);
    const PinholeCamera c = PredCamera();
    const double x0 = -20, y0 = 30, size = 400, scale = 512 / size;
    Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
    k(0, 0) = c.fx * scale;
    k(1, 1) = c.fy * scale;
    k(0, 2) = (c.cx - x0 + 0.5) * scale - 0.5;
    k(1, 2) = (c.cy - y0 + 0.5) * scale - 0.5;
    Rigid3d pose = c.cam_from_world;
    pose.translation /= 1000;
    std::string frames;
    for (int t = 0; t < kFrames; ++t) {
      if (t == skip) continue;
      // numpy-shaped: R (1, 3, 3), t (1, 3) as the checkpoints store them.
      frames += fmt::format("{}\"{}\": {{\"K\": [{}], \"R\": [{}], \"t\": [{}]}}",
                            frames.empty() ? "" : ", ", FrameName(t), MatrixJson(k),
                            MatrixJson(pose.rotation), VectorJson(pose.translation));
    }
    WriteText(dir + "/seq/tracker.json",
              fmt::format("{{\"image_size\": [512, 512], \"crop\": {{\"x0\": {}, \"y0\": {}, "
                          "\"size\": {}}}, \"frames\": {{{}}}}}",
                          x0, y0, size, frames));
    return dir;
  }

  // hrn: see the file comment.
  std::string WriteHrn(const std::string& name, int skip = -1) const {
    const std::string dir = MethodDir(name, "hrn", "");
    const PinholeCamera c = PredCamera();
    const double f = 1015, center = 112, distance = 10, crop = 224, lambda = 10.0 / 610;
    Eigen::Matrix3d k_crop;
    k_crop << f, 0, center, 0, f, crop - 1 - center, 0, 0, 1;
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d tform = k_crop * rz.transpose() * c.K().inverse();
    const Eigen::Vector3d r0(1, -1, -1), t0(0, 0, distance);
    std::vector<std::vector<Eigen::Vector3f>> bfm = world;
    for (auto& frame : bfm) {
      for (auto& v : frame) {
        const Eigen::Vector3d x_c = c.cam_from_world * v.cast<double>();
        v = (r0.asDiagonal() * (lambda * rz.transpose() * x_c - t0)).cast<float>();
      }
    }
    WriteMeshes(dir, bfm);
    std::string frames;
    for (int t = 0; t < kFrames; ++t) {
      if (t == skip) continue;
      frames += fmt::format("{}\"{}\": {{\"tform\": {}}}", frames.empty() ? "" : ", ", FrameName(t),
                            MatrixJson(tform));
    }
    WriteText(dir + "/seq/hrn_cams.json",
              fmt::format("{{\"focal\": {}, \"center\": {}, \"camera_distance\": {}, "
                          "\"crop_size\": {}, \"frames\": {{{}}}}}",
                          f, center, distance, crop, frames));
    return dir;
  }

  // screen: (u, y_file, z_file) with y_file = y_img | H - y_img | H - 1 - y_img.
  std::string WriteScreen(const std::string& name, const std::string& flip,
                          const std::string& written_flip = "") const {
    const std::string file_flip = written_flip.empty() ? flip : written_flip;
    const bool larger = file_flip != "none";
    const std::string dir =
        MethodDir(name, "screen",
                  fmt::format("\"y_flip\": \"{}\", \"depth\": \"{}\"", flip,
                              larger ? "larger-is-closer" : "smaller-is-closer"));
    std::vector<std::vector<Eigen::Vector3f>> frames(kFrames);
    for (int t = 0; t < kFrames; ++t) {
      for (const Eigen::Vector3d& s : screen[t]) {
        double y = s.y();
        if (file_flip == "H") y = kHeight - s.y();
        if (file_flip == "H-1") y = kHeight - 1 - s.y();
        frames[t].emplace_back(s.x(), y, larger ? -s.z() : s.z());
      }
    }
    WriteMeshes(dir, frames);
    return dir;
  }

  // ortho_crop: tform maps (pre-scaled) original pixels to crop pixels.
  static Eigen::Matrix3d CropTform(double prescale) {
    const double mu = 0.5 / prescale, theta = 0.15;
    Eigen::Matrix3d t = Eigen::Matrix3d::Identity();
    t.topLeftCorner<2, 2>() = mu * Eigen::Rotation2Dd(theta).toRotationMatrix();
    t(0, 2) = -40 * mu / 0.5 + 30;
    t(1, 2) = -10 * mu / 0.5 - 60;
    return t;
  }

  std::string WriteOrthoCrop(const std::string& name, double prescale, bool write_prescale = true,
                             int skip = -1, bool inverse_tform = false,
                             const std::string& extra_tform_row = "") const {
    const std::string dir =
        MethodDir(name, "ortho_crop",
                  write_prescale && prescale != 1 ? fmt::format("\"prescale\": {}", prescale) : "");
    const Eigen::Matrix3d tform = CropTform(prescale);
    const double s = 8, tx = 0.01, ty = -0.02, crop = 224, k = crop / 2;
    const double mu = std::sqrt(tform.topLeftCorner<2, 2>().determinant());
    const double lambda = prescale * mu / k;  // depth scale keeping X similar to V
    std::vector<std::vector<Eigen::Vector3f>> flame(kFrames);
    for (int t = 0; t < kFrames; ++t) {
      for (const Eigen::Vector3d& sc : screen[t]) {
        // Invert protocol 5.10: pre-scaled pixel p' = (u + 0.5) prescale - 0.5 -> crop
        // c = tform p' -> ndc = c / k - 1 -> X.
        const Eigen::Vector3d c = tform * Eigen::Vector3d((sc.x() + 0.5) * prescale - 0.5,
                                                          (sc.y() + 0.5) * prescale - 0.5, 1);
        const double x_ndc = c.x() / k - 1, y_ndc = c.y() / k - 1;
        flame[t].emplace_back(x_ndc / s - tx, -y_ndc / s - ty, -(lambda * sc.z()) / s);
      }
    }
    WriteMeshes(dir, flame);
    const Eigen::Matrix3d written = inverse_tform ? Eigen::Matrix3d(tform.inverse()) : tform;
    std::string frames;
    for (int t = 0; t < kFrames; ++t) {
      if (t == skip) continue;
      std::string tform_json = MatrixJson(written);
      if (!extra_tform_row.empty()) {
        tform_json = tform_json.substr(0, tform_json.rfind('[')) + extra_tform_row + "]";
      }
      frames += fmt::format("{}\"{}\": {{\"cam\": [{}, {}, {}], \"tform\": {}, \"crop_size\": {}}}",
                            frames.empty() ? "" : ", ", FrameName(t), s, tx, ty, tform_json, crop);
    }
    WriteText(dir + "/seq/cams.json", fmt::format("{{\"frames\": {{{}}}}}", frames));
    return dir;
  }
};

// RMS residual of the best similarity from `a` onto `b`, and whether it needs a reflection.
inline double SimilarityResidual(const std::vector<Eigen::Vector3f>& a,
                                 const std::vector<Eigen::Vector3f>& b, bool* reflected) {
  Eigen::Matrix3Xd pa(3, a.size()), pb(3, b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    pa.col(i) = a[i].cast<double>();
    pb.col(i) = b[i].cast<double>();
  }
  const Eigen::Matrix4d t = Eigen::umeyama(pa, pb, true);
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sum += ((t.topLeftCorner<3, 3>() * pa.col(i) + t.topRightCorner<3, 1>()) - pb.col(i))
               .squaredNorm();
  }
  // umeyama never returns a reflection; a mirrored set shows up as a large residual, and the
  // determinant of the cross-covariance tells which.
  const Eigen::Matrix3d cov =
      (pb.colwise() - pb.rowwise().mean()) * (pa.colwise() - pa.rowwise().mean()).transpose();
  *reflected = cov.determinant() < 0;
  return std::sqrt(sum / a.size());
}

}  // namespace ssme::test
