#include "metrics/error_map.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video.hpp>
#include <stdexcept>

namespace ssme {
namespace {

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

double OwnErrorMapScale(const ErrorMap& map) {
  double vmax = 0;
  for (float v : map.mean_epe) {
    if (std::isfinite(v)) vmax = std::max<double>(vmax, v);
  }
  return vmax > 0 ? vmax : 1;
}

ErrorMapFiles WriteErrorMap(const ErrorMap& map, const std::string& path_prefix,
                            const ErrorMapWriteOptions& options) {
  CheckSize(map);
  ErrorMapFiles files;
  const double vmax = options.vmax > 0 ? options.vmax : OwnErrorMapScale(map);
  files.vmax = vmax;
  files.tiff = path_prefix + ".tiff";
  files.png = path_prefix + ".png";
  files.json = path_prefix + ".json";
  if (!cv::imwrite(files.tiff, ErrorMapImage(map))) {
    throw std::runtime_error("cannot write " + files.tiff);
  }
  if (!cv::imwrite(files.png, ColorizeErrorMapImage(map, vmax))) {
    throw std::runtime_error("cannot write " + files.png);
  }
  if (options.write_flows && map.flow_h > 0) {
    files.gt_flo = path_prefix + "_gt.flo";
    files.pred_flo = path_prefix + "_pred.flo";
    if (!cv::writeOpticalFlow(files.gt_flo, FlowImage(map.gt_flow, map.width, map.height))) {
      throw std::runtime_error("cannot write " + files.gt_flo);
    }
    if (!cv::writeOpticalFlow(files.pred_flo, FlowImage(map.pred_flow, map.width, map.height))) {
      throw std::runtime_error("cannot write " + files.pred_flo);
    }
  }
  auto basename = [](const std::string& path) {
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
  };
  nlohmann::ordered_json sidecar;
  sidecar["frame"] = map.frame;
  sidecar["width"] = map.width;
  sidecar["height"] = map.height;
  sidecar["quantity"] = "mean over h of |f - f'| (SSME error map)";
  sidecar["units"] = "px";
  sidecar["tiff"] = basename(files.tiff);
  sidecar["png"] = basename(files.png);
  sidecar["colormap"] = "turbo";
  sidecar["vmin"] = files.vmin;
  sidecar["vmax"] = files.vmax;
  sidecar["invalid_color"] = "black";
  if (!files.gt_flo.empty()) {
    sidecar["flow_h"] = map.flow_h;
    sidecar["gt_flo"] = basename(files.gt_flo);
    sidecar["pred_flo"] = basename(files.pred_flo);
    sidecar["flo_unknown"] = kUnknownFlow;
  }
  std::ofstream out(files.json);
  out << sidecar.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write " + files.json);
  return files;
}

}  // namespace ssme
