// ssme.PinholeCamera, ssme.OrthographicCamera, ssme.ScreenCamera, ssme.ortho_crop_camera and
// ssme.Topology / ssme.load_topology (docs/python.md). Every check is the library's: a camera is
// checked by io's ToPinholeCamera as a cameras.json camera is (protocol 1.3), an ortho_crop
// camera by the adapter's checks (protocol 5.10), a topology by the descriptor parser
// (protocol 5.14).

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <Eigen/LU>
#include <cmath>

#include "adapters/camera_conventions.h"
#include "io/dataset_json.h"
#include "python/src/bindings.h"
#include "regions/shipped.h"

namespace ssme::python {

namespace {

using namespace pybind11::literals;

constexpr int kMaxImageSide = 16384;  // protocol 5.3

std::pair<int, int> ImageSizeFrom(const py::handle& value) {
  const std::vector<double> size = NumbersFrom(value, "image_size");
  if (size.size() != 2) {
    throw py::value_error(fmt::format("image_size: expected (W, H), got {} numbers", size.size()));
  }
  for (double side : size) {
    if (side != std::floor(side) || side < 1 || side > kMaxImageSide) {
      throw py::value_error(
          fmt::format("image_size: expected two integers in [1, {}], got ({}, {})", kMaxImageSide,
                      size[0], size[1]));
    }
  }
  return {static_cast<int>(size[0]), static_cast<int>(size[1])};
}

PinholeCameraObject MakePinholeCamera(const py::handle& K, const py::handle& R, const py::handle& t,
                                      const py::handle& dist, const py::handle& image_size) {
  CameraJson json;
  json.K = Matrix3From(K, "K");
  if (!R.is_none()) json.R = Matrix3From(R, "R");
  if (!t.is_none()) json.t = Vector3From(t, "t");
  if (!dist.is_none()) {
    const std::vector<double> coeffs = NumbersFrom(dist, "dist");
    if (coeffs.size() != 0 && coeffs.size() != 4 && coeffs.size() != 5 && coeffs.size() != 8) {
      throw py::value_error(fmt::format(
          "dist: expected 4, 5 or 8 coefficients (k1, k2, p1, p2[, k3[, k4, k5, k6]]), got {}",
          coeffs.size()));
    }
    for (size_t i = 0; i < coeffs.size(); ++i) json.dist.coeffs[i] = coeffs[i];
  }
  PinholeCameraObject camera;
  camera.camera = ToPinholeCamera(json, "PinholeCamera");
  if (!image_size.is_none()) std::tie(camera.width, camera.height) = ImageSizeFrom(image_size);
  return camera;
}

// Pixels of `points` (N, 3) under `project`; NaN where a point has no projection.
template <typename Project>
py::array_t<double> ProjectPoints(const py::handle& points, Project&& project) {
  const py::array array = py::array::ensure(points);
  if (!array || array.ndim() != 2 || array.shape(1) != 3) {
    throw py::value_error("points: expected an array of shape (N, 3)");
  }
  const auto values = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  const py::ssize_t n = values.shape(0);
  py::array_t<double> out({n, py::ssize_t{2}});
  auto in = values.unchecked<2>();
  auto pixels = out.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    Eigen::Vector2d pixel;
    if (project(Eigen::Vector3d(in(i, 0), in(i, 1), in(i, 2)), &pixel)) {
      pixels(i, 0) = pixel.x();
      pixels(i, 1) = pixel.y();
    } else {
      pixels(i, 0) = pixels(i, 1) = std::nan("");
    }
  }
  return out;
}

// "[a, b, c]" of a row; "[[...], [...]]" of a matrix. Zeros print as 0, never -0.
std::string FormatRow(const Eigen::MatrixXd& m, Eigen::Index r) {
  std::string out = "[";
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    out += fmt::format("{}{:.6g}", c ? ", " : "", m(r, c) + 0.0);
  }
  return out + "]";
}

std::string FormatMatrix(const Eigen::MatrixXd& m) {
  std::string out = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) out += (r ? ", " : "") + FormatRow(m, r);
  return out + "]";
}

py::object KeypointsToPython(const Topology& topology) {
  if (topology.keypoints7.empty()) return py::none();
  py::list keypoints;
  for (const SurfacePoint& point : topology.keypoints7) {
    py::dict entry;
    const bool is_vertex = point.vertices[0] == point.vertices[1] &&
                           point.vertices[1] == point.vertices[2] && point.bary[0] == 1.0;
    if (is_vertex) {
      entry["vertex"] = point.vertices[0];
    } else {
      entry["triangle"] = py::make_tuple(point.vertices[0], point.vertices[1], point.vertices[2]);
      entry["bary"] = py::make_tuple(point.bary[0], point.bary[1], point.bary[2]);
    }
    keypoints.append(entry);
  }
  return keypoints;
}

// A keypoint given as a vertex id, a (triangle, bary) pair or a descriptor entry (protocol 5.14).
nlohmann::ordered_json KeypointJson(const py::handle& keypoint, size_t i) {
  const std::string name = fmt::format("keypoints7[{}]", i);
  if (py::isinstance<py::dict>(keypoint)) return JsonFromPython(keypoint, name);
  if ((py::isinstance<py::tuple>(keypoint) || py::isinstance<py::list>(keypoint)) &&
      py::len(keypoint) == 2) {
    const py::sequence pair = keypoint.cast<py::sequence>();
    nlohmann::ordered_json entry = nlohmann::ordered_json::object();
    entry["triangle"] = JsonFromPython(pair[0], name + ".triangle");
    entry["bary"] = JsonFromPython(pair[1], name + ".bary");
    return entry;
  }
  nlohmann::ordered_json entry = nlohmann::ordered_json::object();
  entry["vertex"] = JsonFromPython(keypoint, name);
  return entry;
}

Topology MakeTopology(const py::handle& num_vertices, const py::handle& regions,
                      const py::handle& keypoints7, const py::handle& triangles,
                      const std::string& name) {
  nlohmann::ordered_json json = nlohmann::ordered_json::object();
  json["name"] = name;
  json["num_vertices"] = JsonFromPython(num_vertices, "num_vertices");
  if (!py::isinstance<py::dict>(regions)) {
    throw py::type_error("regions: expected a dict {name: vertex ids}");
  }
  json["regions"] = JsonFromPython(regions, "regions");
  if (!keypoints7.is_none()) {
    nlohmann::ordered_json keypoints = nlohmann::ordered_json::array();
    size_t i = 0;
    for (const py::handle keypoint : keypoints7) keypoints.push_back(KeypointJson(keypoint, i++));
    json["keypoints7"] = std::move(keypoints);
  }
  if (!triangles.is_none()) json["triangles"] = JsonFromPython(triangles, "triangles");
  return ParseTopologyJson(json, "Topology");
}

}  // namespace

void BindCameras(py::module_& m) {
  py::class_<PinholeCameraObject>(m, "PinholeCamera",
                                  "Pinhole camera with OpenCV distortion (protocol 1.3): world to "
                                  "camera X_c = R X + t, pixel u = fx x'' + cx, v = fy y'' + cy.")
      .def(py::init(&MakePinholeCamera), "K"_a, "R"_a = py::none(), "t"_a = py::none(),
           "dist"_a = py::none(), "image_size"_a = py::none(),
           "K: 3x3 intrinsics (zero skew); R: 3x3 rotation (default identity); t: 3 numbers "
           "(default 0); dist: 4, 5 or 8 OpenCV coefficients; image_size: (W, H) of the image the "
           "pixels belong to (required for a GT camera).")
      .def_property_readonly(
          "K", [](const PinholeCameraObject& c) { return MatrixToNumpy(c.camera.K()); })
      .def_property_readonly("R",
                             [](const PinholeCameraObject& c) {
                               return MatrixToNumpy(c.camera.cam_from_world.rotation);
                             })
      .def_property_readonly("t",
                             [](const PinholeCameraObject& c) {
                               return VectorToNumpy(c.camera.cam_from_world.translation);
                             })
      .def_property_readonly("dist",
                             [](const PinholeCameraObject& c) {
                               const auto& k = c.camera.distortion.coeffs;
                               return py::array_t<double>(static_cast<py::ssize_t>(k.size()),
                                                          k.data());
                             })
      .def_property_readonly("fx", [](const PinholeCameraObject& c) { return c.camera.fx; })
      .def_property_readonly("fy", [](const PinholeCameraObject& c) { return c.camera.fy; })
      .def_property_readonly("cx", [](const PinholeCameraObject& c) { return c.camera.cx; })
      .def_property_readonly("cy", [](const PinholeCameraObject& c) { return c.camera.cy; })
      .def_property_readonly("image_size",
                             [](const PinholeCameraObject& c) -> py::object {
                               if (c.width == 0) return py::none();
                               return py::make_tuple(c.width, c.height);
                             })
      .def(
          "project",
          [](const PinholeCameraObject& c, const py::handle& points) {
            return ProjectPoints(points, [&c](const Eigen::Vector3d& x, Eigen::Vector2d* pixel) {
              return c.camera.Project(x, pixel);
            });
          },
          "points"_a, "Pixels (N, 2) of world points (N, 3); NaN where z_c <= 0.")
      .def("__repr__", [](const PinholeCameraObject& c) {
        return fmt::format("ssme.PinholeCamera(fx={:.6g}, fy={:.6g}, cx={:.6g}, cy={:.6g}{}{})",
                           c.camera.fx, c.camera.fy, c.camera.cx, c.camera.cy,
                           c.camera.distortion.IsZero() ? "" : ", distorted",
                           c.width ? fmt::format(", image_size=({}, {})", c.width, c.height) : "");
      });

  py::class_<OrthographicCamera>(m, "OrthographicCamera",
                                 "Orthographic (screen-space) camera (protocol 1.3): "
                                 "(u, v, depth) = A X + b, smaller depth is closer.")
      .def(py::init([](const py::handle& A, const py::handle& b) {
             OrthographicCamera camera;
             camera.A = Matrix3From(A, "A");
             if (!b.is_none()) camera.b = Vector3From(b, "b");
             if (!camera.A.allFinite() || !camera.b.allFinite()) {
               throw py::value_error("OrthographicCamera: A and b must be finite");
             }
             if (camera.A.determinant() == 0) {
               throw py::value_error("OrthographicCamera: A must be invertible");
             }
             return camera;
           }),
           "A"_a, "b"_a = py::none())
      .def_property_readonly("A", [](const OrthographicCamera& c) { return MatrixToNumpy(c.A); })
      .def_property_readonly("b", [](const OrthographicCamera& c) { return VectorToNumpy(c.b); })
      .def(
          "project",
          [](const OrthographicCamera& c, const py::handle& points) {
            return ProjectPoints(points, [&c](const Eigen::Vector3d& x, Eigen::Vector2d* pixel) {
              return c.Project(x, pixel);
            });
          },
          "points"_a, "Pixels (N, 2) of points (N, 3).")
      .def("__repr__", [](const OrthographicCamera& c) {
        return fmt::format("ssme.OrthographicCamera(A={}, b={})", FormatMatrix(c.A),
                           FormatRow(c.b.transpose(), 0));
      });

  py::class_<ScreenCameraObject>(
      m, "ScreenCamera",
      "Vertices in original-image pixels, as the screen adapter reads them (protocol 5.9): the "
      "view vertex is (x, y_img, d) with y_img = y | H - y | H - 1 - y and d = -z or z.")
      .def(py::init([](const std::string& y_flip, const std::string& depth) {
             MakeScreenConvention(y_flip, depth, 1, "ScreenCamera");  // checks the names
             return ScreenCameraObject{y_flip, depth};
           }),
           "y_flip"_a, "depth"_a,
           "y_flip: \"none\", \"H\" (3DDFA-V2) or \"H-1\" (PRNet); depth: \"larger-is-closer\" or "
           "\"smaller-is-closer\".")
      .def_readonly("y_flip", &ScreenCameraObject::y_flip)
      .def_readonly("depth", &ScreenCameraObject::depth)
      .def("__repr__", [](const ScreenCameraObject& c) {
        return fmt::format("ssme.ScreenCamera(y_flip='{}', depth='{}')", c.y_flip, c.depth);
      });

  m.def(
      "ortho_crop_camera",
      [](const py::handle& cam, const py::handle& tform, double crop_size, double prescale) {
        const std::vector<double> s = NumbersFrom(cam, "cam");
        if (s.size() != 3) {
          throw py::value_error(fmt::format("cam: expected [s, tx, ty], got {} numbers", s.size()));
        }
        return CheckedOrthoCropCamera(s[0], s[1], s[2], Matrix3From(tform, "tform"), crop_size,
                                      prescale, "ortho_crop_camera");
      },
      "cam"_a, "tform"_a, "crop_size"_a = 224.0, "prescale"_a = 1.0,
      "The orthographic camera of a DECA / EMOCA crop (protocol 5.10): cam [s, tx, ty], tform "
      "(3x3, original -> crop pixels, skimage's tform.params), crop_size, prescale.");
}

void BindTopology(py::module_& m) {
  py::class_<Topology>(m, "Topology",
                       "A mesh topology descriptor (protocol 5.14): regions, the seven NoW "
                       "keypoints, optionally the triangles.")
      .def(py::init(&MakeTopology), "num_vertices"_a, "regions"_a, "keypoints7"_a = py::none(),
           "triangles"_a = py::none(), "name"_a = "arrays",
           "regions: {name: vertex ids} (at most 32, in order); keypoints7: 7 entries, each a "
           "vertex id, a (triangle, bary) pair or a descriptor entry, in NoW order.")
      .def_readonly("name", &Topology::name)
      .def_readonly("num_vertices", &Topology::num_vertices)
      .def_readonly("region_names", &Topology::region_names)
      .def_property_readonly("regions",
                             [](const Topology& t) {
                               py::dict regions;
                               for (size_t r = 0; r < t.region_names.size(); ++r) {
                                 const auto& ids = t.region_vertices[r];
                                 regions[py::str(t.region_names[r])] = py::array_t<uint32_t>(
                                     static_cast<py::ssize_t>(ids.size()), ids.data());
                               }
                               return regions;
                             })
      .def_property_readonly("keypoints7", &KeypointsToPython)
      .def_property_readonly("triangles",
                             [](const Topology& t) -> py::object {
                               if (!t.triangles) return py::none();
                               return TrianglesToNumpy(*t.triangles);
                             })
      .def("__repr__", [](const Topology& t) {
        std::string regions;
        for (const std::string& name : t.region_names)
          regions += (regions.empty() ? "" : ", ") + name;
        return fmt::format("ssme.Topology(name='{}', num_vertices={}, regions=[{}], keypoints7={})",
                           t.name, t.num_vertices, regions, t.keypoints7.empty() ? "no" : "yes");
      });

  m.def(
      "load_topology",
      [](const std::string& reference, const std::string& base_dir) {
        return LoadTopology(reference, base_dir, "load_topology");
      },
      "reference"_a, "base_dir"_a = ".",
      "A descriptor file (relative to base_dir) or a shipped name such as 'synthetic_gt' "
      "(protocol 5.14).");
  m.def("shipped_regions_dir", &ShippedRegionsDir,
        "The folder of the shipped topology descriptors.");
}

}  // namespace ssme::python
