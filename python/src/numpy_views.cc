// numpy <-> C++ conversions of the extension module (python/src/bindings.h).

#include <fmt/format.h>

#include <cstdint>
#include <cstring>

#include "adapters/camera_conventions.h"
#include "python/src/bindings.h"

namespace ssme::python {

namespace {

std::string ShapeText(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < array.ndim(); ++d) {
    text += fmt::format("{}{}", d ? ", " : "", array.shape(d));
  }
  return text + (array.ndim() == 1 ? ",)" : ")");
}

std::string DtypeText(const py::array& array) { return py::str(array.dtype()).cast<std::string>(); }

bool IsNativeByteOrder(const py::array& array) {
  return array.dtype().attr("isnative").cast<bool>();
}

// np.asarray(value): the same object for an ndarray, a new array for a list or scalar.
py::array AsArray(const py::handle& value, const std::string& name) {
  try {
    return py::array::ensure(value);
  } catch (const py::error_already_set&) {
    throw py::type_error(fmt::format("{}: expected an array", name));
  }
}

template <typename Integer>
Integer LoadIndex(const char* p) {
  Integer value;
  std::memcpy(&value, p, sizeof value);
  return value;
}

// The integer at `p` of numpy kind 'i' or 'u' and `size` bytes; *too_large for a uint64 above
// INT64_MAX.
int64_t ReadIndexValue(const char* p, char kind, py::ssize_t size, bool* too_large) {
  *too_large = false;
  const bool is_signed = kind == 'i';
  switch (size) {
    case 1:
      return is_signed ? LoadIndex<int8_t>(p) : LoadIndex<uint8_t>(p);
    case 2:
      return is_signed ? LoadIndex<int16_t>(p) : LoadIndex<uint16_t>(p);
    case 4:
      return is_signed ? LoadIndex<int32_t>(p) : int64_t{LoadIndex<uint32_t>(p)};
    default:
      if (is_signed) return LoadIndex<int64_t>(p);
      const uint64_t value = LoadIndex<uint64_t>(p);
      *too_large = value > static_cast<uint64_t>(INT64_MAX);
      return static_cast<int64_t>(value);
  }
}

}  // namespace

StridedVertices VerticesView(const py::array& array, const std::string& name) {
  if (array.ndim() != 3 || array.shape(2) != 3) {
    throw py::value_error(fmt::format(
        "{}: expected an array of shape (F, V, 3) (frames, vertices, xyz), got shape {}", name,
        ShapeText(array)));
  }
  const char kind = array.dtype().kind();
  const py::ssize_t size = array.dtype().itemsize();
  if (kind != 'f' || (size != 4 && size != 8) || !IsNativeByteOrder(array)) {
    throw py::type_error(
        fmt::format("{}: expected float32 or float64 values in native byte order, got {}", name,
                    DtypeText(array)));
  }
  if (array.shape(0) < 1 || array.shape(1) < 1) {
    throw py::value_error(fmt::format(
        "{}: expected at least one frame and one vertex, got shape {}", name, ShapeText(array)));
  }
  StridedVertices view;
  view.data = static_cast<const char*>(array.data());
  view.is_double = size == 8;
  view.frames = static_cast<size_t>(array.shape(0));
  view.vertices = static_cast<size_t>(array.shape(1));
  for (int d = 0; d < 3; ++d) view.strides[d] = array.strides(d);
  return view;
}

std::vector<Triangle> TrianglesFrom(const py::array& array, const std::string& name,
                                    size_t num_vertices) {
  if (array.ndim() != 2 || array.shape(1) != 3) {
    throw py::value_error(fmt::format(
        "{}: expected an array of shape (T, 3) (vertex indices per triangle), got shape {}", name,
        ShapeText(array)));
  }
  const char kind = array.dtype().kind();
  const py::ssize_t size = array.dtype().itemsize();
  if ((kind != 'i' && kind != 'u') || !IsNativeByteOrder(array)) {
    throw py::type_error(
        fmt::format("{}: expected integer vertex indices in native byte order, got {}", name,
                    DtypeText(array)));
  }
  const auto* data = static_cast<const char*>(array.data());
  std::vector<Triangle> triangles(static_cast<size_t>(array.shape(0)));
  for (size_t i = 0; i < triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      bool too_large = false;
      const int64_t index = ReadIndexValue(
          data + static_cast<py::ssize_t>(i) * array.strides(0) + k * array.strides(1), kind, size,
          &too_large);
      if (too_large || index < 0 || static_cast<uint64_t>(index) >= num_vertices) {
        throw py::value_error(fmt::format(
            "{}: triangle {} has vertex index {}, outside 0..{} (the mesh has {} vertices)", name,
            i, too_large ? std::string("> 2^63") : std::to_string(index), num_vertices - 1,
            num_vertices));
      }
      triangles[i][k] = static_cast<uint32_t>(index);
    }
  }
  return triangles;
}

std::vector<double> NumbersFrom(const py::handle& value, const std::string& name) {
  const py::array array = AsArray(value, name);
  const char kind = array.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(
        fmt::format("{}: expected numbers, got an array of {}", name, DtypeText(array)));
  }
  const auto numbers =
      py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  return std::vector<double>(numbers.data(), numbers.data() + numbers.size());
}

Eigen::Matrix3d Matrix3From(const py::handle& value, const std::string& name) {
  const py::array array = AsArray(value, name);
  if (array.ndim() != 2 || array.shape(0) != 3 || array.shape(1) != 3) {
    throw py::value_error(
        fmt::format("{}: expected a 3x3 matrix, got shape {}", name, ShapeText(array)));
  }
  const std::vector<double> n = NumbersFrom(array, name);
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = n[3 * r + c];
  }
  return m;
}

Eigen::Vector3d Vector3From(const py::handle& value, const std::string& name) {
  const py::array array = AsArray(value, name);
  if (array.size() != 3 || array.ndim() > 2) {
    throw py::value_error(
        fmt::format("{}: expected 3 numbers, got shape {}", name, ShapeText(array)));
  }
  const std::vector<double> n = NumbersFrom(array, name);
  return {n[0], n[1], n[2]};
}

py::array_t<double> MatrixToNumpy(const Eigen::Matrix3d& matrix) {
  py::array_t<double> out({3, 3});
  auto view = out.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) view(r, c) = matrix(r, c);
  }
  return out;
}

py::array_t<double> VectorToNumpy(const Eigen::Vector3d& vector) {
  py::array_t<double> out(3);
  for (int c = 0; c < 3; ++c) out.mutable_at(c) = vector[c];
  return out;
}

py::array_t<uint32_t> TrianglesToNumpy(const std::vector<Triangle>& triangles) {
  py::array_t<uint32_t> out({static_cast<py::ssize_t>(triangles.size()), py::ssize_t{3}});
  if (!triangles.empty()) {
    std::memcpy(out.mutable_data(), triangles.data(), triangles.size() * sizeof(Triangle));
  }
  return out;
}

FrameCamera ToFrameCamera(const py::handle& camera, int gt_width, int gt_height,
                          const std::string& name) {
  if (py::isinstance<PinholeCameraObject>(camera)) {
    const auto& pinhole = camera.cast<const PinholeCameraObject&>();
    if (pinhole.width > 0 && (pinhole.width != gt_width || pinhole.height != gt_height)) {
      return {PinholeInGtPixels(pinhole.camera, pinhole.width, pinhole.height, gt_width, gt_height),
              std::nullopt};
    }
    return {pinhole.camera, std::nullopt};
  }
  if (py::isinstance<OrthographicCamera>(camera)) {
    return {camera.cast<const OrthographicCamera&>(), std::nullopt};
  }
  if (py::isinstance<ScreenCameraObject>(camera)) {
    const auto& screen = camera.cast<const ScreenCameraObject&>();
    return {OrthographicCamera{},
            MakeScreenConvention(screen.y_flip, screen.depth, gt_height, name)};
  }
  throw py::type_error(fmt::format(
      "{}: expected an ssme.PinholeCamera, ssme.OrthographicCamera or ssme.ScreenCamera, got {}",
      name, py::str(py::type::of(camera)).cast<std::string>()));
}

py::object CameraToPython(const Camera& camera) {
  if (const auto* pinhole = std::get_if<PinholeCamera>(&camera)) {
    return py::cast(PinholeCameraObject{*pinhole, 0, 0});
  }
  return py::cast(std::get<OrthographicCamera>(camera));
}

nlohmann::ordered_json JsonFromPython(const py::handle& value, const std::string& name) {
  using Json = nlohmann::ordered_json;
  if (value.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance<py::int_>(value)) return value.cast<int64_t>();
  if (py::isinstance<py::float_>(value)) return value.cast<double>();
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::dict>(value)) {
    Json object = Json::object();
    for (const auto& [key, item] : value.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key)) {
        throw py::type_error(fmt::format("{}: keys must be strings", name));
      }
      const std::string k = key.cast<std::string>();
      object[k] = JsonFromPython(item, fmt::format("{}[{}]", name, Json(k).dump()));
    }
    return object;
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    Json array = Json::array();
    size_t i = 0;
    for (const py::handle item : value) {
      array.push_back(JsonFromPython(item, fmt::format("{}[{}]", name, i++)));
    }
    return array;
  }
  if (py::isinstance<py::array>(value) || py::hasattr(value, "dtype")) {
    // numpy arrays and scalars (np.int64(3), ...) through their Python values.
    return JsonFromPython(value.attr("tolist")(), name);
  }
  throw py::type_error(fmt::format("{}: cannot use a value of type {}", name,
                                   py::str(py::type::of(value)).cast<std::string>()));
}

}  // namespace ssme::python
