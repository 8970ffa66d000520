#include "adapters/temporal_filter.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>
#include <list>
#include <mutex>

#include "core/error.h"

namespace ssme {

namespace {

// A base frame in the filter's (u, v, d) coordinates.
struct ScreenFrame {
  MeshFrame frame;
  std::vector<Eigen::Vector3d> uvd;
  std::vector<uint8_t> valid;
};

std::shared_ptr<const ScreenFrame> ToScreen(MeshFrame frame) {
  auto screen = std::make_shared<ScreenFrame>();
  const size_t n = frame.vertices.size();
  screen->uvd.resize(n);
  screen->valid.assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x_view = ToView(frame.camera, frame.vertices[i].cast<double>());
    Eigen::Vector2d pixel;
    if (!ProjectView(frame.camera, x_view, &pixel)) continue;
    screen->uvd[i] = {pixel.x(), pixel.y(), x_view.z()};
    screen->valid[i] = 1;
  }
  screen->frame = std::move(frame);
  return screen;
}

class TemporalFilterSource : public FrameSource {
 public:
  TemporalFilterSource(std::shared_ptr<const FrameSource> base, double sigma)
      : base_(std::move(base)),
        radius_(TemporalKernelRadius(sigma)),
        kernel_(TemporalKernel(sigma)),
        capacity_(4 * static_cast<size_t>(radius_) + 8) {}

  size_t NumFrames() const override { return base_->NumFrames(); }
  bool HasFrame(size_t t) const override { return base_->HasFrame(t); }
  const std::vector<Triangle>& Triangles() const override { return base_->Triangles(); }
  std::string FrameName(size_t t) const override { return base_->FrameName(t); }

  MeshFrame LoadFrame(size_t t) const override {
    if (!HasFrame(t)) {
      throw InputError(fmt::format("frame {} is missing from the prediction", FrameName(t)));
    }
    const std::shared_ptr<const ScreenFrame> center = Get(t);
    const size_t n = center->uvd.size();
    const bool ortho = IsOrthographic(center->frame.camera);
    const size_t first = t >= static_cast<size_t>(radius_) ? t - radius_ : 0;
    const size_t last = std::min(NumFrames() - 1, t + radius_);
    std::vector<std::shared_ptr<const ScreenFrame>> window;
    std::vector<double> weights;
    for (size_t k = first; k <= last; ++k) {
      if (!HasFrame(k)) continue;
      std::shared_ptr<const ScreenFrame> frame = k == t ? center : Get(k);
      if (frame->uvd.size() != n) {
        throw InputError(fmt::format("temporal filter: frame {} has {} vertices, frame {} has {}",
                                     FrameName(k), frame->uvd.size(), FrameName(t), n));
      }
      if (IsOrthographic(frame->frame.camera) != ortho) {
        throw InputError(
            fmt::format("temporal filter: frames {} and {} use different camera models",
                        FrameName(k), FrameName(t)));
      }
      window.push_back(std::move(frame));
      weights.push_back(kernel_[static_cast<size_t>(static_cast<long>(k - t) + radius_)]);
    }

    MeshFrame out = center->frame;
    Rigid3d world_from_cam;
    Eigen::Matrix3d a_inverse = Eigen::Matrix3d::Identity();
    if (ortho) {
      a_inverse = std::get<OrthographicCamera>(out.camera).A.inverse();
    } else {
      world_from_cam = std::get<PinholeCamera>(out.camera).cam_from_world.Inverse();
    }
    for (size_t i = 0; i < n; ++i) {
      if (!center->valid[i]) continue;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double weight = 0;
      for (size_t w = 0; w < window.size(); ++w) {
        if (!window[w]->valid[i]) continue;
        sum += weights[w] * window[w]->uvd[i];
        weight += weights[w];
      }
      const Eigen::Vector3d s = sum / weight;
      if (ortho) {
        const auto& camera = std::get<OrthographicCamera>(out.camera);
        out.vertices[i] = (a_inverse * (s - camera.b)).cast<float>();
      } else {
        const auto& camera = std::get<PinholeCamera>(out.camera);
        Eigen::Vector3d direction;
        if (!camera.ViewRay(s.head<2>(), &direction)) continue;
        out.vertices[i] = (world_from_cam * (s.z() * direction)).cast<float>();
      }
    }
    return out;
  }

 private:
  std::shared_ptr<const ScreenFrame> Get(size_t t) const {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto it = cache_.begin(); it != cache_.end(); ++it) {
        if (it->first == t) {
          cache_.splice(cache_.begin(), cache_, it);
          return cache_.front().second;
        }
      }
    }
    // Loaded outside the lock: two threads may load the same frame once each, which is harmless.
    std::shared_ptr<const ScreenFrame> screen = ToScreen(base_->LoadFrame(t));
    std::lock_guard<std::mutex> lock(mutex_);
    cache_.emplace_front(t, screen);
    while (cache_.size() > capacity_) cache_.pop_back();
    return screen;
  }

  std::shared_ptr<const FrameSource> base_;
  int radius_;
  std::vector<double> kernel_;
  size_t capacity_;
  mutable std::mutex mutex_;
  mutable std::list<std::pair<size_t, std::shared_ptr<const ScreenFrame>>> cache_;
};

}  // namespace

int TemporalKernelRadius(double sigma) {
  if (!(sigma >= kMinTemporalSigma && sigma <= kMaxTemporalSigma)) {
    throw InputError(fmt::format("temporal_sigma must be a number of frames in [{}, {}] (got {})",
                                 kMinTemporalSigma, kMaxTemporalSigma, sigma));
  }
  return static_cast<int>(std::ceil(3 * sigma));
}

std::vector<double> TemporalKernel(double sigma) {
  const int r = TemporalKernelRadius(sigma);
  std::vector<double> w(2 * r + 1);
  for (int j = -r; j <= r; ++j) w[j + r] = std::exp(-(j * j) / (2 * sigma * sigma));
  return w;
}

std::shared_ptr<const FrameSource> MakeTemporalFilter(std::shared_ptr<const FrameSource> base,
                                                      double sigma) {
  return std::make_shared<TemporalFilterSource>(std::move(base), sigma);
}

}  // namespace ssme
