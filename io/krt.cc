#include "io/krt.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <charconv>
#include <cmath>
#include <map>

#include "core/error.h"
#include "io/file_io.h"
#include "io/mesh_io.h"

namespace ssme {
namespace {

// KRT files are a few kB (one block per camera); anything near this limit is not a KRT.
constexpr size_t kMaxKrtBytes = size_t{64} << 20;

struct Line {
  std::string_view text;
  size_t number = 0;  // 1-based
};

std::vector<Line> SplitLines(std::string_view text) {
  std::vector<Line> lines;
  size_t pos = 0, number = 0;
  while (pos < text.size()) {
    const size_t eol = text.find('\n', pos);
    const size_t stop = eol == std::string_view::npos ? text.size() : eol;
    std::string_view line = text.substr(pos, stop - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back({line, ++number});
    pos = eol == std::string_view::npos ? text.size() : eol + 1;
  }
  return lines;
}

bool IsBlank(std::string_view s) { return s.find_first_not_of(" \t") == std::string_view::npos; }

std::string_view Trim(std::string_view s) {
  const size_t b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

class KrtParser {
 public:
  KrtParser(const std::string& text, const std::string& source)
      : lines_(SplitLines(text)), source_(source) {}

  std::vector<KrtCamera> Parse() {
    std::vector<KrtCamera> cameras;
    std::map<std::string, size_t> first_line;
    size_t i = 0;
    while (true) {
      while (i < lines_.size() && IsBlank(lines_[i].text)) ++i;
      if (i == lines_.size()) break;
      const Line& name_line = lines_[i++];
      const std::string name(Trim(name_line.text));
      if (name.find_first_of(" \t") != std::string::npos) {
        Fail(name_line.number,
             "camera name '{}' contains whitespace (expected a name line such as '400002' "
             "starting a 9-line block)",
             name);
      }
      if (const auto it = first_line.find(name); it != first_line.end()) {
        Fail(name_line.number, "duplicate camera '{}' (first defined on line {})", name,
             it->second);
      }
      first_line.emplace(name, name_line.number);

      double k[3][3], dist[5], rt[3][4];
      for (int r = 0; r < 3; ++r) {
        ReadRow(&i, name, fmt::format("row {} of K", r + 1), 3, k[r]);
      }
      ReadRow(&i, name, "distortion (k1 k2 p1 p2 k3)", 5, dist);
      for (int r = 0; r < 3; ++r) {
        ReadRow(&i, name, fmt::format("row {} of [R|t]", r + 1), 4, rt[r]);
      }
      const size_t k_line = name_line.number + 1;
      const size_t rt_line = name_line.number + 5;
      if (i < lines_.size() && !IsBlank(lines_[i].text)) {
        Fail(lines_[i].number, "expected a blank line after the block of camera '{}'", name);
      }

      KrtCamera cam;
      cam.name = name;
      PinholeCamera& c = cam.camera;
      if (k[0][1] != 0.0) {
        Fail(k_line, "camera '{}': K has non-zero skew K[0][1] = {} (not supported, protocol 1)",
             name, k[0][1]);
      }
      if (k[1][0] != 0.0) Fail(k_line + 1, "camera '{}': K[1][0] = {} must be 0", name, k[1][0]);
      if (k[2][0] != 0.0 || k[2][1] != 0.0 || k[2][2] != 1.0) {
        Fail(k_line + 2, "camera '{}': third row of K is ({} {} {}), expected (0 0 1)", name,
             k[2][0], k[2][1], k[2][2]);
      }
      if (!(k[0][0] > 0) || !(k[1][1] > 0)) {
        Fail(k_line, "camera '{}': focal lengths must be positive (fx = {}, fy = {})", name,
             k[0][0], k[1][1]);
      }
      c.fx = k[0][0];
      c.fy = k[1][1];
      c.cx = k[0][2];
      c.cy = k[1][2];
      for (int j = 0; j < 5; ++j) c.distortion.coeffs[j] = dist[j];
      Eigen::Matrix3d R;
      for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col) R(r, col) = rt[r][col];
        c.cam_from_world.translation[r] = rt[r][3];
      }
      const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
      const double det = R.determinant();
      if (ortho > 1e-4 || det < 0) {
        Fail(rt_line, "camera '{}': R is not a rotation (|R^T R - I| = {:.3g}, det R = {:.6g})",
             name, ortho, det);
      }
      c.cam_from_world.rotation = R;
      if (const std::string problem = CameraRangeProblem(c); !problem.empty()) {
        Fail(k_line, "camera '{}' is out of range: {} (protocol 1.6)", name, problem);
      }
      cameras.push_back(std::move(cam));
    }
    if (cameras.empty()) {
      throw InputError(fmt::format("{}: no cameras (empty KRT file)", source_));
    }
    return cameras;
  }

 private:
  template <typename... Args>
  [[noreturn]] void Fail(size_t line, fmt::format_string<Args...> format, Args&&... args) const {
    throw InputError(
        fmt::format("{}:{}: {}", source_, line, fmt::format(format, std::forward<Args>(args)...)));
  }

  void ReadRow(size_t* i, const std::string& camera, const std::string& what, int count,
               double* out) const {
    if (*i == lines_.size()) {
      Fail(lines_.empty() ? 1 : lines_.back().number + 1,
           "file ends inside the block of camera '{}': missing {}", camera, what);
    }
    const Line& line = lines_[(*i)++];
    if (IsBlank(line.text)) {
      Fail(line.number, "camera '{}': missing {} (blank line)", camera, what);
    }
    const char* p = line.text.data();
    const char* end = p + line.text.size();
    int n = 0;
    while (true) {
      while (p < end && (*p == ' ' || *p == '\t')) ++p;
      if (p == end) break;
      const char* tok_end = p;
      while (tok_end < end && *tok_end != ' ' && *tok_end != '\t') ++tok_end;
      const std::string_view token(p, tok_end - p);
      if (n == count) {
        Fail(line.number, "camera '{}': {} has more than {} numbers", camera, what, count);
      }
      const char* q = p;
      if (q + 1 < tok_end && *q == '+') ++q;
      double v = 0;
      const auto [ptr, ec] = std::from_chars(q, tok_end, v);
      if (ec == std::errc::result_out_of_range && ptr == tok_end) {
        Fail(line.number, "camera '{}': {}: '{}' is out of range", camera, what, token);
      }
      if (ec != std::errc() || ptr != tok_end) {
        Fail(line.number, "camera '{}': {}: '{}' is not a number", camera, what, token);
      }
      if (!std::isfinite(v)) {
        Fail(line.number, "camera '{}': {}: '{}' is not finite", camera, what, token);
      }
      out[n++] = v;
      p = tok_end;
    }
    if (n != count) {
      Fail(line.number, "camera '{}': {} has {} numbers, expected {}", camera, what, n, count);
    }
  }

  std::vector<Line> lines_;
  const std::string& source_;
};

}  // namespace

std::vector<KrtCamera> ParseKrt(const std::string& text, const std::string& source_name) {
  return KrtParser(text, source_name).Parse();
}

std::vector<KrtCamera> ReadKrt(const std::string& path) {
  return ParseKrt(ReadFileToString(path, kMaxKrtBytes), path);
}

void WriteKrt(const std::string& path, const std::vector<KrtCamera>& cameras) {
  fmt::memory_buffer out;
  auto it = std::back_inserter(out);
  for (const KrtCamera& cam : cameras) {
    const PinholeCamera& c = cam.camera;
    const auto& d = c.distortion.coeffs;
    if (d[5] != 0 || d[6] != 0 || d[7] != 0) {
      throw InputError(fmt::format(
          "{}: camera '{}' has k4..k6 distortion, which a KRT file (5 coefficients) cannot hold",
          path, cam.name));
    }
    // "{}" on a double is the shortest text that parses back to the same double.
    fmt::format_to(it, "{}\n", cam.name);
    fmt::format_to(it, "{} 0 {}\n0 {} {}\n0 0 1\n", c.fx, c.cx, c.fy, c.cy);
    fmt::format_to(it, "{} {} {} {} {}\n", d[0], d[1], d[2], d[3], d[4]);
    const Eigen::Matrix3d& R = c.cam_from_world.rotation;
    const Eigen::Vector3d& t = c.cam_from_world.translation;
    for (int r = 0; r < 3; ++r) {
      fmt::format_to(it, "{} {} {} {}\n", R(r, 0), R(r, 1), R(r, 2), t[r]);
    }
    fmt::format_to(it, "\n");
  }
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) throw InputError(fmt::format("{}: cannot open for writing", path));
  const bool ok = std::fwrite(out.data(), 1, out.size(), file) == out.size();
  if (std::fclose(file) != 0 || !ok) throw InputError(fmt::format("{}: write failed", path));
}

}  // namespace ssme
