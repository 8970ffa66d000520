#include "io/error_export.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video.hpp>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "io/png_io.h"

namespace ssme {
namespace {

constexpr const char* kFaceBoxKeyword = "ssme:face_box";

void CheckSize(const ErrorMap& map) {
  const size_t n = static_cast<size_t>(map.width) * map.height;
  if (map.width <= 0 || map.height <= 0 || map.mean_epe.size() != n) {
    throw std::invalid_argument(
        fmt::format("error map of frame {} has inconsistent size", map.frame));
  }
}

constexpr float kUnknownFlow = 1e10f;

cv::Mat ErrorMapImage(const ErrorMap& map) {  // CV_32FC1
  CheckSize(map);
  cv::Mat image(map.height, map.width, CV_32FC1);
  for (int y = 0; y < map.height; ++y) {
    std::copy_n(&map.mean_epe[static_cast<size_t>(y) * map.width], map.width, image.ptr<float>(y));
  }
  return image;
}

cv::Mat ColorizeErrorMapImage(const ErrorMap& map, double vmax) {
  CheckSize(map);
  if (!(vmax > 0)) throw std::invalid_argument("ColorizeErrorMap: vmax must be > 0");
  cv::Mat levels(map.height, map.width, CV_8UC1);
  cv::Mat invalid(map.height, map.width, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      const float value = map.mean_epe[static_cast<size_t>(y) * map.width + x];
      if (std::isnan(value)) {
        invalid.at<uint8_t>(y, x) = 255;
        levels.at<uint8_t>(y, x) = 0;
      } else {
        const double level = 255.0 * std::clamp(value / vmax, 0.0, 1.0);
        levels.at<uint8_t>(y, x) = static_cast<uint8_t>(std::lround(level));
      }
    }
  }
  cv::Mat color;
  cv::applyColorMap(levels, color, cv::COLORMAP_TURBO);
  color.setTo(cv::Scalar(0, 0, 0), invalid);
  return color;
}

// CV_32FC2, NaN replaced by Middlebury's unknown value.
cv::Mat FlowImage(const std::vector<float>& flow, int width, int height) {
  if (flow.size() != 2 * static_cast<size_t>(width) * height) {
    throw std::invalid_argument("FlowImage: flow has the wrong size");
  }
  cv::Mat image(height, width, CV_32FC2);
  for (int y = 0; y < height; ++y) {
    auto* row = image.ptr<cv::Vec2f>(y);
    for (int x = 0; x < width; ++x) {
      const size_t i = 2 * (static_cast<size_t>(y) * width + x);
      const bool known = !std::isnan(flow[i]) && !std::isnan(flow[i + 1]);
      row[x] = known ? cv::Vec2f(flow[i], flow[i + 1]) : cv::Vec2f(kUnknownFlow, kUnknownFlow);
    }
  }
  return image;
}

// The Middlebury .flo file of a CV_32FC2 flow. OpenCV writes it only to a path, so it goes
// through a temporary file of its own.
std::string FloBytes(const cv::Mat& flow) {
  static std::atomic<uint64_t> counter{0};
  const std::filesystem::path temp = std::filesystem::temp_directory_path() /
                                     fmt::format("ssme_flow.{}.{}.flo", ::getpid(), counter++);
  const bool written = cv::writeOpticalFlow(temp.string(), flow);
  std::string bytes;
  if (written) {
    std::ifstream in(temp, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::error_code ec;
  std::filesystem::remove(temp, ec);
  if (!written || bytes.empty()) {
    throw std::runtime_error("cannot write the .flo file " + temp.string());
  }
  return bytes;
}

}  // namespace

std::vector<uint8_t> ColorizeErrorMap(const ErrorMap& map, double vmax) {
  const cv::Mat image = ColorizeErrorMapImage(map, vmax);
  return std::vector<uint8_t>(image.data, image.data + image.total() * image.elemSize());
}

std::vector<uint8_t> EncodeErrorMapPng(const ErrorMap& map, double vmax) {
  // The cv::Mat, not ColorizeErrorMap's bytes: a byte vector would encode as a 1-row grey image.
  std::vector<uchar> png;
  if (!cv::imencode(".png", ColorizeErrorMapImage(map, vmax), png)) {
    throw std::runtime_error("PNG encoding of an error map failed");
  }
  return std::vector<uint8_t>(png.begin(), png.end());
}

std::vector<uint8_t> EncodeShadingPng(const std::vector<float>& shade, int width, int height) {
  if (width <= 0 || height <= 0 || shade.size() != static_cast<size_t>(width) * height) {
    throw std::invalid_argument("EncodeShadingPng: shade does not have width x height values");
  }
  cv::Mat levels(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float value = shade[static_cast<size_t>(y) * width + x];
      levels.at<uint8_t>(y, x) =
          std::isnan(value)
              ? 255
              : static_cast<uint8_t>(std::lround(255.0 * std::clamp(value, 0.f, 1.f)));
    }
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", levels, png)) throw std::runtime_error("PNG encoding failed");
  return std::vector<uint8_t>(png.begin(), png.end());
}

std::string EncodeGtRenderPng(const std::vector<float>& shade, int width, int height,
                              const std::optional<PixelBox>& face_box) {
  const std::vector<uint8_t> png = EncodeShadingPng(shade, width, height);
  const std::string bytes(png.begin(), png.end());
  if (!face_box || face_box->Empty()) return bytes;
  return AddPngText(
      bytes, kFaceBoxKeyword,
      fmt::format("{} {} {} {}", face_box->x0, face_box->y0, face_box->x1, face_box->y1));
}

std::optional<PixelBox> GtRenderFaceBox(const std::string& png) {
  const std::optional<std::string> text = FindPngText(png, kFaceBoxKeyword);
  if (!text) return std::nullopt;
  std::istringstream in(*text);
  PixelBox box;
  std::string rest;
  if (!(in >> box.x0 >> box.y0 >> box.x1 >> box.y1) || (in >> rest) || box.x0 < 0 || box.y0 < 0 ||
      box.Empty()) {
    return std::nullopt;
  }
  return box;
}

namespace {
cv::Mat DecodeFigurePng(const std::string& png) {
  if (png.empty()) return {};
  const cv::Mat bytes(1, static_cast<int>(png.size()), CV_8UC1, const_cast<char*>(png.data()));
  return cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
}
}  // namespace

std::optional<std::string> CropPngTile(const std::string& png, const PixelBox& box, int max_side) {
  const cv::Mat image = DecodeFigurePng(png);
  if (image.empty()) return std::nullopt;
  const cv::Rect rect =
      cv::Rect(box.x0, box.y0, box.Width(), box.Height()) & cv::Rect(0, 0, image.cols, image.rows);
  if (rect.empty()) return std::nullopt;
  cv::Mat tile = image(rect);
  const int longer = std::max(rect.width, rect.height);
  if (max_side > 0 && longer > max_side) {
    const double scale = static_cast<double>(max_side) / longer;
    cv::Mat small;
    cv::resize(tile, small,
               cv::Size(std::max(1, static_cast<int>(std::lround(rect.width * scale))),
                        std::max(1, static_cast<int>(std::lround(rect.height * scale)))),
               0, 0, cv::INTER_AREA);
    tile = small;
  }
  std::vector<uchar> out;
  if (!cv::imencode(".png", tile, out)) return std::nullopt;
  return std::string(out.begin(), out.end());
}

std::optional<PngContent> InspectPng(const std::string& png) {
  const cv::Mat image = DecodeFigurePng(png);
  if (image.empty()) return std::nullopt;
  PngContent content;
  content.width = image.cols;
  content.height = image.rows;
  cv::Mat grey;
  std::vector<cv::Mat> channels;
  cv::split(image, channels);
  grey = channels[0];
  // Black: 0 in every colour channel (an alpha channel, the 2nd of 2 or the 4th of 4, is not one).
  for (int c = 1; c < std::min<int>(channels.size(), 3); ++c) {
    if (channels.size() != 2) grey = grey | channels[c];
  }
  std::vector<cv::Point> lit;
  cv::findNonZero(grey, lit);
  if (!lit.empty()) {
    const cv::Rect r = cv::boundingRect(lit);
    content.non_black = PixelBox{r.x, r.y, r.x + r.width, r.y + r.height};
  }
  return content;
}

double OwnErrorMapScale(const ErrorMap& map) {
  double vmax = 0;
  for (float v : map.mean_epe) {
    if (std::isfinite(v)) vmax = std::max<double>(vmax, v);
  }
  return vmax > 0 ? vmax : 1;
}

ErrorMapEncoding EncodeErrorMap(const ErrorMap& map, const std::string& basename,
                                const ErrorMapWriteOptions& options) {
  CheckSize(map);
  ErrorMapEncoding encoded;
  encoded.vmax = options.vmax > 0 ? options.vmax : OwnErrorMapScale(map);
  auto encode = [](const char* extension, const cv::Mat& image) {
    std::vector<uchar> bytes;
    if (!cv::imencode(extension, image, bytes)) {
      throw std::runtime_error(fmt::format("{} encoding of an error map failed", extension));
    }
    return std::string(bytes.begin(), bytes.end());
  };
  if (options.write_tiff) encoded.tiff = encode(".tiff", ErrorMapImage(map));
  if (options.write_png) encoded.png = encode(".png", ColorizeErrorMapImage(map, encoded.vmax));
  if (options.write_flows && map.flow_h > 0) {
    encoded.gt_flo = FloBytes(FlowImage(map.gt_flow, map.width, map.height));
    encoded.pred_flo = FloBytes(FlowImage(map.pred_flow, map.width, map.height));
  }
  nlohmann::ordered_json sidecar;
  sidecar["frame"] = map.frame;
  sidecar["width"] = map.width;
  sidecar["height"] = map.height;
  sidecar["quantity"] = "mean over h of |f - f'| (SSME error map)";
  sidecar["units"] = "px";
  if (!encoded.tiff.empty()) sidecar["tiff"] = basename + ".tiff";
  if (!encoded.png.empty()) sidecar["png"] = basename + ".png";
  sidecar["colormap"] = "turbo";
  sidecar["vmin"] = 0.0;
  sidecar["vmax"] = encoded.vmax;
  sidecar["invalid_color"] = "black";
  if (!encoded.gt_flo.empty()) {
    sidecar["flow_h"] = map.flow_h;
    sidecar["gt_flo"] = basename + "_gt.flo";
    sidecar["pred_flo"] = basename + "_pred.flo";
    sidecar["flo_unknown"] = kUnknownFlow;
  }
  encoded.json = sidecar.dump(2) + "\n";
  return encoded;
}

ErrorMapFiles WriteErrorMap(const ErrorMap& map, const std::string& path_prefix,
                            const ErrorMapWriteOptions& options) {
  const size_t slash = path_prefix.find_last_of('/');
  const std::string basename =
      slash == std::string::npos ? path_prefix : path_prefix.substr(slash + 1);
  const ErrorMapEncoding encoded = EncodeErrorMap(map, basename, options);
  ErrorMapFiles files;
  files.vmax = encoded.vmax;
  auto write = [](const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw std::runtime_error("cannot write " + path);
  };
  if (!encoded.tiff.empty()) write(files.tiff = path_prefix + ".tiff", encoded.tiff);
  if (!encoded.png.empty()) write(files.png = path_prefix + ".png", encoded.png);
  if (!encoded.gt_flo.empty()) {
    write(files.gt_flo = path_prefix + "_gt.flo", encoded.gt_flo);
    write(files.pred_flo = path_prefix + "_pred.flo", encoded.pred_flo);
  }
  write(files.json = path_prefix + ".json", encoded.json);
  return files;
}

std::string ErrorPlyBytes(const std::vector<Eigen::Vector3f>& vertices,
                          const std::vector<Triangle>& triangles, const std::vector<float>& errors,
                          double color_max, const std::string& where) {
  static_assert(std::endian::native == std::endian::little, "the PLY writer assumes little endian");
  if (errors.size() != vertices.size()) {
    throw InputError(
        fmt::format("{}: {} errors for {} vertices", where, errors.size(), vertices.size()));
  }
  if (!(color_max > 0)) {
    color_max = 0;
    for (float e : errors) {
      if (std::isfinite(e)) color_max = std::max(color_max, static_cast<double>(e));
    }
    if (!(color_max > 0)) color_max = 1;
  }
  cv::Mat levels(1, static_cast<int>(std::max<size_t>(errors.size(), 1)), CV_8UC1, cv::Scalar(0));
  for (size_t i = 0; i < errors.size(); ++i) {
    const double x = std::isfinite(errors[i]) ? std::clamp(errors[i] / color_max, 0.0, 1.0) : 0.0;
    levels.at<uint8_t>(0, static_cast<int>(i)) = static_cast<uint8_t>(std::lround(255 * x));
  }
  cv::Mat colours;
  cv::applyColorMap(levels, colours, cv::COLORMAP_TURBO);  // BGR

  std::ostringstream file;
  file << "ply\nformat binary_little_endian 1.0\n"
       << "comment per-vertex scan-to-mesh distance; colour = TURBO(error / " << color_max << ")\n"
       << "element vertex " << vertices.size() << "\n"
       << "property float x\nproperty float y\nproperty float z\nproperty float error\n"
       << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
       << "element face " << triangles.size() << "\n"
       << "property list uchar uint vertex_indices\nend_header\n";
  std::vector<char> buffer;
  buffer.reserve(vertices.size() * 19 + triangles.size() * 13);
  auto put = [&buffer](const void* data, size_t n) {
    const char* c = static_cast<const char*>(data);
    buffer.insert(buffer.end(), c, c + n);
  };
  for (size_t i = 0; i < vertices.size(); ++i) {
    put(vertices[i].data(), 3 * sizeof(float));
    put(&errors[i], sizeof(float));
    const cv::Vec3b bgr = colours.at<cv::Vec3b>(0, static_cast<int>(i));
    uint8_t rgb[3] = {bgr[2], bgr[1], bgr[0]};
    if (!std::isfinite(errors[i])) rgb[0] = rgb[1] = rgb[2] = 128;
    put(rgb, 3);
  }
  for (const Triangle& t : triangles) {
    const uint8_t three = 3;
    put(&three, 1);
    put(t.data(), 3 * sizeof(uint32_t));
  }
  return file.str() + std::string(buffer.begin(), buffer.end());
}

void WriteErrorPly(const std::string& path, const std::vector<Eigen::Vector3f>& vertices,
                   const std::vector<Triangle>& triangles, const std::vector<float>& errors,
                   double color_max) {
  const std::string bytes = ErrorPlyBytes(vertices, triangles, errors, color_max, path);
  std::ofstream file(path, std::ios::binary);
  if (!file) throw InputError(fmt::format("{}: cannot open for writing", path));
  file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!file) throw InputError(fmt::format("{}: write failed", path));
}

}  // namespace ssme
