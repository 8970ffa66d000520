#pragma once

// The pieces of the ssme._ssme extension module (docs/python.md): cameras and topologies
// (cameras_module.cc), the metrics on arrays (metrics_module.cc), the file-based entry points
// (data_module.cc), and the numpy conversions they share (numpy_views.cc).
//
// Errors: ssme::InputError and ssme::UsageError become ssme.InputError / ssme.UsageError, both
// subclasses of ValueError, with the library's message unchanged; an argument of the wrong shape
// is a ValueError and one of the wrong type a TypeError, both naming the argument and what it must
// be.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/topology.h"
#include "python/src/array_frames.h"

namespace ssme::python {

namespace py = pybind11;

// ssme.PinholeCamera: a pinhole camera (protocol 1.3) with, optionally, the size of the image its
// pixels belong to. A GT camera's image size is the evaluation image; a predicted camera's, when it
// differs from the GT's, is folded into K as the perspective adapter does (protocol 5.8).
struct PinholeCameraObject {
  PinholeCamera camera;
  int width = 0, height = 0;  // 0: no image size given
};

// ssme.ScreenCamera: vertices given in original-image pixels, as the screen adapter reads them
// (protocol 5.9).
struct ScreenCameraObject {
  std::string y_flip, depth;
};

void BindCameras(py::module_& m);
void BindTopology(py::module_& m);
void BindMetrics(py::module_& m);
void BindData(py::module_& m);

// --- numpy conversions (numpy_views.cc) ---

// A view of `array` (shape (F, V, 3), float32 or float64 in native byte order, any strides).
// ValueError / TypeError naming `name` otherwise. The array must outlive the view.
StridedVertices VerticesView(const py::array& array, const std::string& name);

// The (T, 3) integer array `array` as triangles, each index in [0, num_vertices). One copy.
std::vector<Triangle> TrianglesFrom(const py::array& array, const std::string& name,
                                    size_t num_vertices);

// A fixed-size float64 matrix or vector from an array-like of exactly that shape.
Eigen::Matrix3d Matrix3From(const py::handle& value, const std::string& name);
Eigen::Vector3d Vector3From(const py::handle& value, const std::string& name);
// Any number of float64 values, flattened.
std::vector<double> NumbersFrom(const py::handle& value, const std::string& name);

py::array_t<double> MatrixToNumpy(const Eigen::Matrix3d& matrix);
py::array_t<double> VectorToNumpy(const Eigen::Vector3d& vector);
py::array_t<uint32_t> TrianglesToNumpy(const std::vector<Triangle>& triangles);

// The camera of one frame for the engine, in pixels of the gt_width x gt_height GT image: an
// ssme.PinholeCamera, ssme.OrthographicCamera or ssme.ScreenCamera; TypeError naming `name`
// otherwise.
FrameCamera ToFrameCamera(const py::handle& camera, int gt_width, int gt_height,
                          const std::string& name);
// The Python object of a camera the adapters produced (already in GT pixels).
py::object CameraToPython(const Camera& camera);

// A Python value (dict, list, tuple, str, bool, int, float, None, numpy array or scalar) as JSON;
// TypeError naming `name` for anything else.
nlohmann::ordered_json JsonFromPython(const py::handle& value, const std::string& name);

}  // namespace ssme::python
