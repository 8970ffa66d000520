#include "synthetic/generator.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/error.h"
#include "io/dataset_json.h"
#include "io/krt.h"
#include "io/mesh_io.h"
#include "synthetic/face_model.h"
#include "synthetic/motion.h"
#include "synthetic/rig.h"

namespace ssme::synthetic {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
constexpr double kPi = std::numbers::pi;

enum class Format { kPerspective, kOrthoCrop, kScreenH, kScreenH1, kMpt, kHrn };
enum class Topo { kFlame, kBfm };

// Error model of a simulated tracker (synthetic/README.md). Angles in degrees, lengths in mm,
// errors applied in the GT camera frame about the head centre.
struct ErrorModel {
  double identity_blend = 0;  // beta: identity estimate (1 - beta) truth + beta mean face
  double identity_bias = 0;   // amplitude of the tracker's own 5-bump field (per subject)
  double expr_gain = 1;       // gamma: activations under-fit by this factor
  double expr_jitter = 0;     // i.i.d. per-frame N(0, s^2) added to each activation
  double expr_smooth = 0;     // smooth noise (period 20-80 frames) added to each activation
  double rot_jitter = 0, rot_smooth = 0;      // per axis
  double trans_jitter = 0, trans_smooth = 0;  // x, y; z times depth_factor
  double depth_factor = 1;
  double rot_drift = 0, trans_drift = 0;  // per frame, random fixed direction (a slow drift)
  double frame_field = 0;                 // per-frame random 4-bump field (dense regression noise)
  double detector_max_angle = 0;  // frames whose face-to-camera angle exceeds it are missing
};

struct Tracker {
  std::string folder, name;
  Format format = Format::kPerspective;
  Topo topo = Topo::kFlame;
  std::string category;
  double temporal_sigma = 0;
  ErrorModel error;
};

Tracker MakeTracker(std::string folder, std::string name, Format format, Topo topo,
                    std::string category, double temporal_sigma, ErrorModel error) {
  Tracker t;
  t.folder = std::move(folder);
  t.name = std::move(name);
  t.format = format;
  t.topo = topo;
  t.category = std::move(category);
  t.temporal_sigma = temporal_sigma;
  t.error = error;
  return t;
}

std::vector<Tracker> Trackers() {
  std::vector<Tracker> t;
  t.push_back(MakeTracker("flowface_like", "FlowFace-like", Format::kPerspective, Topo::kFlame,
                          "sequence", 0,
                          {.identity_blend = 0.05,
                           .identity_bias = 0.4,
                           .expr_gain = 0.97,
                           .expr_smooth = 0.02,
                           .rot_jitter = 0.02,
                           .rot_smooth = 0.12,
                           .trans_jitter = 0.04,
                           .trans_smooth = 0.25,
                           .depth_factor = 4}));
  t.push_back(MakeTracker("deca_like", "DECA-like", Format::kOrthoCrop, Topo::kFlame,
                          "single-image", 2.0,
                          {.identity_blend = 0.6,
                           .identity_bias = 2.0,
                           .expr_gain = 0.6,
                           .expr_jitter = 0.08,
                           .rot_jitter = 0.8,
                           .trans_jitter = 1.0,
                           .depth_factor = 6,
                           .detector_max_angle = 72}));
  t.push_back(MakeTracker("3ddfa_like", "3DDFA-like", Format::kScreenH, Topo::kBfm, "single-image",
                          2.0,
                          {.identity_blend = 0.5,
                           .identity_bias = 2.5,
                           .expr_gain = 0.5,
                           .expr_jitter = 0.1,
                           .rot_jitter = 1.0,
                           .trans_jitter = 1.3,
                           .depth_factor = 6}));
  t.push_back(MakeTracker("prnet_like", "PRNet-like", Format::kScreenH1, Topo::kBfm, "single-image",
                          0,
                          {.identity_blend = 0.4,
                           .identity_bias = 3.0,
                           .expr_gain = 0.7,
                           .expr_jitter = 0.1,
                           .rot_jitter = 1.2,
                           .trans_jitter = 1.6,
                           .depth_factor = 6,
                           .frame_field = 0.8}));
  t.push_back(MakeTracker("mpt_like", "MPT-like", Format::kMpt, Topo::kFlame, "sequence", 0,
                          {.identity_blend = 0.2,
                           .identity_bias = 1.0,
                           .expr_gain = 0.85,
                           .expr_smooth = 0.05,
                           .rot_jitter = 0.05,
                           .rot_smooth = 0.15,
                           .trans_jitter = 0.08,
                           .trans_smooth = 0.3,
                           .depth_factor = 4,
                           .rot_drift = 0.03,
                           .trans_drift = 0.06}));
  t.push_back(MakeTracker("hrn_like", "HRN-like", Format::kHrn, Topo::kBfm, "single-image", 2.0,
                          {.identity_blend = 0.3,
                           .identity_bias = 1.5,
                           .expr_gain = 0.75,
                           .expr_jitter = 0.06,
                           .rot_jitter = 0.7,
                           .trans_jitter = 0.9,
                           .depth_factor = 6}));
  return t;
}

const char* kExpressionNames[4] = {"jaw_open", "smile", "blink", "cheek_puff"};
// The face centre in the canonical frame, about which tracker errors rotate.
const Eigen::Vector3d kHeadCentre(0, -5, 20);

struct SequencePlan {
  std::string id, subject, segment, camera;
  int subject_index = 0, camera_index = 0;
  std::vector<std::string> frames;
  ScriptParams params;
};

std::vector<SequencePlan> Plan(const SynthConfig& config) {
  std::vector<SequencePlan> plans;
  std::vector<int> segments_per_subject(config.num_subjects, 0);
  // Cameras cycle frontal, +40, below, -40, above-left; every third sequence has a head turn
  // away from its camera (a detector failure for trackers with a detector_max_angle).
  const int camera_cycle[5] = {0, 1, 3, 2, 4};
  for (int i = 0; i < config.num_sequences; ++i) {
    SequencePlan p;
    p.subject_index = i % config.num_subjects;
    p.subject = fmt::format("synth{:03d}", p.subject_index + 1);
    p.camera_index = camera_cycle[i % 5];
    // Blinks happen in every sequence; the segments perform the other three expressions.
    const int kEmphasis[3] = {kJawOpen, kSmile, kCheekPuff};
    const int emphasis = kEmphasis[(i + i / 3) % 3];
    const int k = segments_per_subject[p.subject_index]++;
    p.segment = fmt::format("E{:03d}_{}", k + 1, kExpressionNames[emphasis]);
    p.params.num_frames = config.num_frames;
    p.params.emphasis = emphasis;
    p.params.yaw_amplitude = 12;
    plans.push_back(p);
  }
  return plans;
}

Json Matrix(const Eigen::Matrix3d& m) {
  Json rows = Json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}
Json Vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

void WriteJson(const std::string& path, const Json& json) {
  std::ofstream out(path, std::ios::binary);
  out << json.dump(1) << "\n";
  if (!out) throw InputError(fmt::format("{}: cannot write", path));
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw InputError(fmt::format("{}: cannot write", path));
}

// A <frame>_transform.txt (protocol 5.5): 3 rows [R|t] mapping head to world, every number in
// shortest round-trip form so that the reader gets the same doubles.
std::string HeadPoseText(const Rigid3d& world_from_head) {
  std::string text;
  for (int r = 0; r < 3; ++r) {
    const Eigen::Matrix3d& R = world_from_head.rotation;
    text += fmt::format("{} {} {} {}\n", R(r, 0), R(r, 1), R(r, 2), world_from_head.translation[r]);
  }
  return text;
}

Eigen::Matrix3d SmallRotation(const Eigen::Vector3d& degrees) {
  const double angle = degrees.norm() * kPi / 180.0;
  if (angle == 0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, degrees.normalized()).toRotationMatrix();
}

Eigen::Vector3d RandomDirection(Rng& rng) {
  Eigen::Vector3d d = rng.Normal3();
  return d.norm() > 0 ? d.normalized() : Eigen::Vector3d::UnitX();
}

// Weak-perspective fit (u, v) ~ alpha (X, sign Y) + (bx, by) in the least-squares sense over all
// vertices: the closed form of the 3-parameter linear problem (centred coordinates).
struct WeakFit {
  double alpha = 1, bx = 0, by = 0;
};
WeakFit FitWeakPerspective(const std::vector<Eigen::Vector2d>& xy, double y_sign,
                           const std::vector<Eigen::Vector2d>& target) {
  const double n = static_cast<double>(xy.size());
  Eigen::Vector2d m = Eigen::Vector2d::Zero(), c = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < xy.size(); ++i) {
    m += Eigen::Vector2d(xy[i].x(), y_sign * xy[i].y());
    c += target[i];
  }
  m /= n;
  c /= n;
  double num = 0, den = 0;
  for (size_t i = 0; i < xy.size(); ++i) {
    const Eigen::Vector2d p = Eigen::Vector2d(xy[i].x(), y_sign * xy[i].y()) - m;
    num += p.dot(target[i] - c);
    den += p.squaredNorm();
  }
  WeakFit fit;
  fit.alpha = num / den;
  fit.bx = c.x() - fit.alpha * m.x();
  fit.by = c.y() - fit.alpha * m.y();
  return fit;
}

// Square crop around the projected vertices: centre of the bounding box, side = factor x its
// larger extent; crop pixel = a * original + b with a = crop_size / side.
Eigen::Matrix3d CropTransform(const std::vector<Eigen::Vector2d>& pixels, double side_factor,
                              double fixed_side, double crop_size, Rng& rng, double jitter) {
  Eigen::Vector2d lo = pixels[0], hi = pixels[0];
  for (const auto& p : pixels) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector2d extent = hi - lo;
  double side = fixed_side > 0 ? fixed_side : side_factor * extent.maxCoeff();
  Eigen::Vector2d centre = 0.5 * (lo + hi);
  centre += jitter * side * Eigen::Vector2d(rng.Normal(), rng.Normal());
  side *= 1 + jitter * rng.Normal();
  const double a = crop_size / side;
  Eigen::Matrix3d tform = Eigen::Matrix3d::Identity();
  tform(0, 0) = a;
  tform(1, 1) = a;
  tform(0, 2) = 0.5 * crop_size - a * centre.x();
  tform(1, 2) = 0.5 * crop_size - a * centre.y();
  return tform;
}

struct Context {
  const SynthConfig& config;
  const Rig& rig;
  const FaceModel& gt;
  const FaceModel& flame;
  const FaceModel& bfm;
  std::string gt_dir, pred_dir;
};

// Deformed canonical points of a topology under an identity and activations.
std::vector<Eigen::Vector3d> Deform(
    const std::vector<Eigen::Vector3d>& rest,
    const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& id, const ExpressionWeights& w,
    const RbfField* extra) {
  std::vector<Eigen::Vector3d> out(rest.size());
  for (size_t i = 0; i < rest.size(); ++i) {
    out[i] = id(rest[i]) + ExpressionDisplacement(rest[i], w);
    if (extra) out[i] += extra->Evaluate(rest[i]);
  }
  return out;
}

TriangleMesh ToMesh(const std::vector<Eigen::Vector3d>& v, const std::vector<Triangle>& tris) {
  TriangleMesh mesh;
  mesh.vertices.reserve(v.size());
  for (const auto& p : v) mesh.vertices.push_back(p.cast<float>());
  mesh.triangles = tris;
  return mesh;
}

void WriteMethodJson(const std::string& dir, const Tracker& tracker, const FaceModel& model) {
  Json method;
  method["name"] = tracker.name;
  static const char* kAdapters[] = {"perspective", "ortho_crop", "screen", "screen", "mpt", "hrn"};
  method["adapter"] = kAdapters[static_cast<int>(tracker.format)];
  method["topology"] = model.topology.name;
  method["category"] = tracker.category;
  Json options = Json::object();
  if (tracker.format == Format::kScreenH || tracker.format == Format::kScreenH1) {
    options["y_flip"] = tracker.format == Format::kScreenH ? "H" : "H-1";
    options["depth"] = "larger-is-closer";
  }
  if (tracker.format == Format::kMpt) options["units_to_mm"] = 1000;
  if (tracker.temporal_sigma > 0) options["temporal_sigma"] = tracker.temporal_sigma;
  method["options"] = options;
  WriteJson(dir + "/method.json", method);
}

// A tracker's estimate of one frame in the GT camera's frame: its canonical shape, the shape in
// camera coordinates pc = R_total canon + t_total, and pc's undistorted pinhole pixels.
struct FrameEstimate {
  std::vector<Eigen::Vector3d> canon, pc;
  std::vector<Eigen::Vector2d> pix;
  Eigen::Vector3d centre_cam;  // the head centre in camera coordinates
  Eigen::Matrix3d R_total;
  Eigen::Vector3d t_total;
};

// Writes frame `frame`'s mesh in the tracker's native format; returns its per-frame camera
// entry (cams.json, tracker.json, hrn_cams.json), or null for formats without one.
Json WriteTrackerFrame(const Context& ctx, const Tracker& tracker, const FaceModel& model,
                       const std::vector<Triangle>& tris, const PinholeCamera& cam,
                       const FrameEstimate& f, const std::string& mesh_base, Rng& crop_rng) {
  const int W = ctx.rig.width, H = ctx.rig.height;
  const std::vector<Eigen::Vector3d>& pc = f.pc;
  const std::vector<Eigen::Vector2d>& pix = f.pix;
  switch (tracker.format) {
    case Format::kPerspective: {
      std::vector<Eigen::Vector3d> world(pc.size());
      const Rigid3d world_from_cam = cam.cam_from_world.Inverse();
      for (size_t i = 0; i < pc.size(); ++i) world[i] = world_from_cam * pc[i];
      WriteObj(mesh_base + ".obj", ToMesh(world, tris));
      return nullptr;
    }
    case Format::kOrthoCrop: {
      const Eigen::Matrix3d tform = CropTransform(pix, 1.15, 0, 224, crop_rng, 0.02);
      std::vector<Eigen::Vector2d> xy(pc.size()), target(pc.size());
      std::vector<Eigen::Vector3d> flame(pc.size());
      for (size_t i = 0; i < pc.size(); ++i) {
        const Eigen::Vector3d d = (pc[i] - f.centre_cam) / 1000.0;  // FLAME space, metres
        flame[i] = {d.x(), -d.y(), -d.z()};
        xy[i] = {flame[i].x(), flame[i].y()};
        target[i] = (tform * Eigen::Vector3d(pix[i].x(), pix[i].y(), 1)).head<2>();
      }
      // crop c_x = 112 s X + 112 (s tx + 1), c_y = -112 s Y + 112 (1 - s ty).
      const WeakFit fit = FitWeakPerspective(xy, -1, target);
      const double sc = fit.alpha / 112.0;
      const double tx = (fit.bx / 112.0 - 1) / sc, ty = (1 - fit.by / 112.0) / sc;
      WriteObj(mesh_base + ".obj", ToMesh(flame, tris));
      return {{"cam", {sc, tx, ty}}, {"tform", Matrix(tform)}, {"crop_size", 224}};
    }
    case Format::kScreenH:
    case Format::kScreenH1: {
      std::vector<Eigen::Vector2d> xy(pc.size());
      for (size_t i = 0; i < pc.size(); ++i) xy[i] = (pc[i] - f.centre_cam).head<2>();
      const WeakFit fit = FitWeakPerspective(xy, 1, pix);
      const double flip = tracker.format == Format::kScreenH ? H : H - 1;
      std::vector<Eigen::Vector3d> screen(pc.size());
      for (size_t i = 0; i < pc.size(); ++i) {
        const double y_img = fit.alpha * xy[i].y() + fit.by;
        const double depth = fit.alpha * (pc[i].z() - f.centre_cam.z());  // away from camera
        screen[i] = {fit.alpha * xy[i].x() + fit.bx, flip - y_img, -depth};
      }
      TriangleMesh mesh = ToMesh(screen, tris);
      if (tracker.format == Format::kScreenH) {
        // Vertex colours, as 3DDFA-V2's dumps carry: a skin tone shaded by height.
        for (const auto& p : model.rest) {
          const float shade = static_cast<float>(0.9 + 0.1 * std::tanh(p.y() / 80.0));
          mesh.colors.emplace_back(0.86f * shade, 0.66f * shade, 0.56f * shade);
        }
      }
      WriteObj(mesh_base + ".obj", mesh);
      return nullptr;
    }
    case Format::kMpt: {
      std::vector<Eigen::Vector3d> metres(f.canon.size());
      for (size_t i = 0; i < f.canon.size(); ++i) metres[i] = f.canon[i] / 1000.0;
      WritePly(mesh_base + ".ply", ToMesh(metres, tris));
      const int S = std::max(W, H), x0 = (W - S) / 2, y0 = (H - S) / 2;
      const double r = 512.0 / S;
      Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
      K(0, 0) = cam.fx * r;
      K(1, 1) = cam.fy * r;
      K(0, 2) = (cam.cx - x0 + 0.5) * r - 0.5;
      K(1, 2) = (cam.cy - y0 + 0.5) * r - 0.5;
      return {{"K", Matrix(K)}, {"R", Matrix(f.R_total)}, {"t", Vector(f.t_total / 1000.0)}};
    }
    case Format::kHrn: {
      // Deep3DFaceRecon aligns faces to a fixed scale: the crop side makes a fx = focal, so its
      // fixed camera reproduces the image up to the principal point, which is folded in as a
      // shear of the shape (the depth axis keeps its length): exact projections, a slightly
      // wrong 3D shape, as a fixed-focal method gets.
      constexpr double kFocal = 1015, kCentre = 112, kDistance = 10, kCrop = 224;
      const Eigen::Matrix3d tform =
          CropTransform(pix, 0, cam.fx * kCrop / kFocal, kCrop, crop_rng, 0.01);
      const double a = tform(0, 0), bx = tform(0, 2), by = tform(1, 2);
      const double k = 0.01;  // mm -> BFM units (about decimetres)
      std::vector<Eigen::Vector3d> bfm(pc.size());
      for (size_t i = 0; i < pc.size(); ++i) {
        const Eigen::Vector3d& P = pc[i];
        const Eigen::Vector3d x_cv(
            k * (a * cam.fx / kFocal * P.x() + (a * cam.cx + bx - kCentre) / kFocal * P.z()),
            k * (a * cam.fy / kFocal * P.y() +
                 (a * cam.cy + by - (kCrop - 1 - kCentre)) / kFocal * P.z()),
            k * P.z());
        bfm[i] = {x_cv.x(), -x_cv.y(), kDistance - x_cv.z()};
      }
      WriteObj(mesh_base + ".obj", ToMesh(bfm, tris));
      return {{"tform", Matrix(tform)}};
    }
  }
  return nullptr;
}

// The sequence's camera file of the tracker's format (none for screen-space dumps).
void WriteTrackerCameras(const Context& ctx, const Tracker& tracker, const PinholeCamera& cam,
                         const std::string& seq_dir, const Json& frames) {
  const int W = ctx.rig.width, H = ctx.rig.height;
  switch (tracker.format) {
    case Format::kPerspective: {
      Json camera = {{"K", Matrix(cam.K())},
                     {"R", Matrix(cam.cam_from_world.rotation)},
                     {"t", Vector(cam.cam_from_world.translation)},
                     {"dist", Json::array()}};
      for (int i = 0; i < 5; ++i) camera["dist"].push_back(cam.distortion.coeffs[i]);
      WriteJson(seq_dir + "/cameras.json", {{"image_size", {W, H}}, {"camera", camera}});
      break;
    }
    case Format::kOrthoCrop:
      WriteJson(seq_dir + "/cams.json", {{"frames", frames}});
      break;
    case Format::kMpt: {
      const int S = std::max(W, H);
      WriteJson(seq_dir + "/tracker.json",
                {{"image_size", {512, 512}},
                 {"crop", {{"x0", (W - S) / 2}, {"y0", (H - S) / 2}, {"size", S}}},
                 {"frames", frames}});
      break;
    }
    case Format::kHrn:
      WriteJson(seq_dir + "/hrn_cams.json", {{"focal", 1015},
                                             {"center", 112},
                                             {"camera_distance", 10},
                                             {"crop_size", 224},
                                             {"frames", frames}});
      break;
    default:
      break;
  }
}

// One simulated tracker's output for every sequence: its method.json, then per sequence the
// error model's noise streams (drawn in a fixed order, so missing frames shift no stream), each
// frame's estimate in the native format, and the camera file.
void WriteTracker(const Context& ctx, const Tracker& tracker,
                  const std::vector<SequencePlan>& plans, const std::vector<Identity>& identities,
                  const std::vector<SequenceScript>& scripts) {
  const std::string dir = ctx.pred_dir + "/" + tracker.folder;
  fs::create_directories(dir);
  const FaceModel& model = tracker.topo == Topo::kFlame ? ctx.flame : ctx.bfm;
  const ErrorModel& e = tracker.error;
  WriteMethodJson(dir, tracker, model);

  std::vector<Triangle> tris = model.triangles;
  if (tracker.format == Format::kScreenH) {
    for (Triangle& t : tris) std::swap(t[1], t[2]);  // 3DDFA-V2 writes the opposite winding
  }

  for (size_t s = 0; s < plans.size(); ++s) {
    const SequencePlan& plan = plans[s];
    const SequenceScript& script = scripts[s];
    const PinholeCamera& cam = ctx.rig.cameras[plan.camera_index].camera;
    const Eigen::Matrix3d& Rc = cam.cam_from_world.rotation;
    const Eigen::Vector3d& tc = cam.cam_from_world.translation;
    const int n = static_cast<int>(plan.frames.size());
    Rng rng(DeriveSeed(ctx.config.seed, "tracker/" + tracker.folder + "/" + plan.id));
    Rng subject_rng(DeriveSeed(ctx.config.seed, "bias/" + tracker.folder + "/" + plan.subject));

    const Identity& truth = identities[plan.subject_index];
    const RbfField bias = RandomField(subject_rng, 5, e.identity_bias);
    auto identity = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
      return (1 - e.identity_blend) * truth.Apply(p) + e.identity_blend * p + bias.Evaluate(p);
    };
    std::array<std::vector<double>, 4> expr_smooth;
    for (auto& c : expr_smooth) c = SmoothNoise(rng, n, e.expr_smooth, 20);
    std::array<std::vector<double>, 3> rot_smooth, trans_smooth;
    for (auto& c : rot_smooth) c = SmoothNoise(rng, n, e.rot_smooth, 25);
    for (auto& c : trans_smooth) c = SmoothNoise(rng, n, e.trans_smooth, 25);
    const Eigen::Vector3d rot_drift_dir = RandomDirection(rng);
    const Eigen::Vector3d trans_drift_dir = RandomDirection(rng);

    const std::string seq_dir = dir + "/" + plan.id;
    fs::create_directories(seq_dir + "/meshes");
    Json frames = Json::object();
    for (int t = 0; t < n; ++t) {
      // Draw every random number of the frame first, so missing frames do not shift the streams.
      ExpressionWeights w = script.weights[t];
      for (int k = 0; k < 4; ++k) {
        w[k] = e.expr_gain * w[k] + expr_smooth[k][t] + e.expr_jitter * rng.Normal();
      }
      const Eigen::Vector3d rot_noise = e.rot_jitter * rng.Normal3();
      Eigen::Vector3d trans_noise = e.trans_jitter * rng.Normal3();
      const RbfField frame_field = RandomField(rng, 4, e.frame_field);
      Rng crop_rng(
          DeriveSeed(ctx.config.seed, fmt::format("crop/{}/{}/{}", tracker.folder, plan.id, t)));

      const Rigid3d head = script.poses[t].WorldFromCanonical();
      if (e.detector_max_angle > 0) {
        const Eigen::Vector3d forward = head.rotation * Eigen::Vector3d::UnitZ();
        const Eigen::Vector3d to_camera =
            (cam.cam_from_world.Inverse().translation - head * kHeadCentre).normalized();
        const double angle = std::acos(std::clamp(forward.dot(to_camera), -1.0, 1.0)) * 180 / kPi;
        if (angle > e.detector_max_angle) continue;  // the face detector fails: no output
      }

      const Eigen::Vector3d drot =
          rot_noise + Eigen::Vector3d(rot_smooth[0][t], rot_smooth[1][t], rot_smooth[2][t]) +
          e.rot_drift * t * rot_drift_dir;
      Eigen::Vector3d dtrans =
          trans_noise +
          Eigen::Vector3d(trans_smooth[0][t], trans_smooth[1][t], trans_smooth[2][t]) +
          e.trans_drift * t * trans_drift_dir;
      dtrans.z() *= e.depth_factor;
      const Eigen::Matrix3d dR = SmallRotation(drot);
      FrameEstimate f;
      f.centre_cam = Rc * (head * kHeadCentre) + tc;
      // cam' = dR (Rc (head c) + tc - h) + h + dT = R_total c + t_total.
      f.R_total = dR * Rc * head.rotation;
      f.t_total = dR * (Rc * head.translation + tc - f.centre_cam) + f.centre_cam + dtrans;
      f.canon = Deform(model.rest, identity, w, e.frame_field > 0 ? &frame_field : nullptr);
      f.pc.resize(f.canon.size());
      for (size_t i = 0; i < f.canon.size(); ++i) f.pc[i] = f.R_total * f.canon[i] + f.t_total;
      f.pix.resize(f.pc.size());  // undistorted pinhole projection
      for (size_t i = 0; i < f.pc.size(); ++i) {
        f.pix[i] = {cam.fx * f.pc[i].x() / f.pc[i].z() + cam.cx,
                    cam.fy * f.pc[i].y() / f.pc[i].z() + cam.cy};
      }
      const std::string& frame = plan.frames[t];
      Json entry = WriteTrackerFrame(ctx, tracker, model, tris, cam, f,
                                     seq_dir + "/meshes/" + frame, crop_rng);
      if (!entry.is_null()) frames[frame] = std::move(entry);
    }
    WriteTrackerCameras(ctx, tracker, cam, seq_dir, frames);
  }
}

}  // namespace

SynthConfig ConfigForSize(const std::string& size) {
  SynthConfig c;
  c.size = size;
  if (size == "demo") {
    c.num_sequences = 3;
    c.num_frames = 60;
    c.num_subjects = 2;
    c.scale = 0.25;
  } else if (size == "full") {
    c.num_sequences = 86;
    c.num_frames = 90;
    c.num_subjects = 6;
    c.scale = 1.0;
  } else if (size == "tiny") {
    c.num_sequences = 2;
    c.num_frames = 12;
    c.num_subjects = 1;
    c.scale = 0.125;
  } else {
    throw UsageError(fmt::format("unknown size \"{}\" (expected demo, full or tiny)", size));
  }
  return c;
}

std::vector<std::string> TrackerFolders() {
  std::vector<std::string> names;
  for (const Tracker& t : Trackers()) names.push_back(t.folder);
  return names;
}

void GenerateDataset(const SynthConfig& config, const std::string& out_dir) {
  const FaceModel gt = BuildGtModel(), flame = BuildFlameLikeModel(), bfm = BuildBfmLikeModel();
  const Rig rig = MultifaceRig(config.scale);
  Context ctx{config, rig, gt, flame, bfm, out_dir + "/gt", out_dir + "/pred"};
  fs::create_directories(ctx.gt_dir);
  fs::create_directories(ctx.pred_dir);

  std::vector<SequencePlan> plans = Plan(config);
  std::vector<Identity> identities;
  for (int s = 0; s < config.num_subjects; ++s) {
    Rng rng(DeriveSeed(config.seed, fmt::format("identity/{}", s)));
    identities.push_back(RandomIdentity(rng));
  }
  std::vector<SequenceScript> scripts;
  Json sequences = Json::array();
  std::vector<std::string> frame_lists(config.num_subjects);
  for (size_t i = 0; i < plans.size(); ++i) {
    SequencePlan& p = plans[i];
    p.camera = rig.cameras[p.camera_index].name;
    p.id = fmt::format("{}--{}--{}", p.subject, p.segment, p.camera);
    const int start = 100 + 7 * static_cast<int>(i);  // Multiface frame numbers are per capture
    for (int t = 0; t < config.num_frames; ++t)
      p.frames.push_back(fmt::format("{:06d}", start + t));
    // Every third sequence turns the head 45 degrees away from a side camera.
    if (i % 3 == 1) p.params.extreme_yaw = p.camera_index == 2 ? 45 : -45;
    Rng rng(DeriveSeed(config.seed, "script/" + p.id));
    scripts.push_back(MakeScript(p.params, rng));

    const std::string mesh_dir = ctx.gt_dir + "/" + p.subject + "/tracked_mesh/" + p.segment;
    fs::create_directories(mesh_dir);
    const Identity& id = identities[p.subject_index];
    auto identity = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return id.Apply(x); };
    for (int t = 0; t < config.num_frames; ++t) {
      // Multiface's layout (protocol 5.5): the mesh head-relative, the head pose beside it.
      const Rigid3d head = scripts.back().poses[t].WorldFromCanonical();
      const std::vector<Eigen::Vector3d> canon =
          Deform(gt.rest, identity, scripts.back().weights[t], nullptr);
      std::vector<Eigen::Vector3f> relative(canon.size());
      for (size_t v = 0; v < canon.size(); ++v) relative[v] = canon[v].cast<float>();
      WriteMultifaceBin(mesh_dir + "/" + p.frames[t] + ".bin", relative);
      WriteTextFile(mesh_dir + "/" + p.frames[t] + "_transform.txt", HeadPoseText(head));
      frame_lists[p.subject_index] += p.segment + " " + p.frames[t] + "\n";
    }
    sequences.push_back({{"id", p.id},
                         {"subject", p.subject},
                         {"segment", p.segment},
                         {"camera", p.camera},
                         {"frames", p.frames}});
  }
  for (int s = 0; s < config.num_subjects; ++s) {
    const std::string subject = fmt::format("synth{:03d}", s + 1);
    fs::create_directories(ctx.gt_dir + "/" + subject);
    WriteKrt(ctx.gt_dir + "/" + subject + "/KRT", rig.cameras);
    WriteTextFile(ctx.gt_dir + "/" + subject + "/frame_list.txt", frame_lists[s]);
  }
  Json bench;
  bench["name"] = "synthetic-" + config.size;
  bench["image_size"] = {rig.width, rig.height};
  bench["units"] = "mm";
  bench["topology"] = gt.topology.name;
  bench["sequences"] = sequences;
  WriteJson(ctx.gt_dir + "/benchmark.json", bench);

  for (const Tracker& tracker : Trackers()) WriteTracker(ctx, tracker, plans, identities, scripts);
}

void WriteTopologyDescriptors(const std::string& dir) {
  fs::create_directories(dir);
  for (const FaceModel& m : {BuildGtModel(), BuildBfmLikeModel(), BuildFlameLikeModel()}) {
    WriteTopologyJson(dir + "/" + m.topology.name + ".json", m.topology);
  }
}

}  // namespace ssme::synthetic
