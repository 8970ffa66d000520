#include "io/mesh_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <system_error>
#include <type_traits>

#include "core/error.h"
#include "io/file_io.h"

namespace ssme {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the binary PLY and .bin readers assume a little-endian host");

// At most this many characters of an offending token are quoted in a message.
constexpr size_t kMaxQuoted = 40;

std::string Quote(std::string_view token) {
  std::string out(token.substr(0, kMaxQuoted));
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  if (token.size() > kMaxQuoted) out += "...";
  return "'" + out + "'";
}

bool IsSpace(char c) { return c == ' ' || c == '\t'; }

const char* SkipSpaces(const char* p, const char* end) {
  while (p < end && IsSpace(*p)) ++p;
  return p;
}

const char* TokenEnd(const char* p, const char* end) {
  while (p < end && !IsSpace(*p)) ++p;
  return p;
}

// std::from_chars does not take a leading '+', which some exporters write.
const char* SkipPlus(const char* p, const char* end) {
  if (p + 1 < end && *p == '+' && (p[1] == '.' || (p[1] >= '0' && p[1] <= '9'))) return p + 1;
  return p;
}

// Parses one whitespace-delimited float token at p (p points at a non-space). from_chars<float>
// rounds the decimal straight to float, so a file written with shortest round-trip digits reads
// back bit-exactly (parsing to double first would round twice).
enum class NumStatus { kOk, kGarbage, kRange, kNonFinite };

// A number whose magnitude is below the type's range (from_chars reports result_out_of_range,
// e.g. "1e-50" for float) is a valid tiny value: it becomes the nearest float (0 or a denormal).
// Only overflow ("1e40" for float) is an error.
template <typename T>
bool Underflow(const char* q, const char* token_end, T* out) {
  double d = 0;
  const auto [ptr, ec] = std::from_chars(q, token_end, d);
  if (ptr != token_end) return false;
  if (ec == std::errc()) {
    if (std::abs(d) >= 1) return false;
    *out = static_cast<T>(d);
    return true;
  }
  if (ec != std::errc::result_out_of_range) return false;
  const char* e = std::find_if(q, token_end, [](char c) { return c == 'e' || c == 'E'; });
  if (e + 1 >= token_end || e[1] != '-') return false;
  *out = *q == '-' ? -T(0) : T(0);
  return true;
}

template <typename T>
NumStatus ParseReal(const char* p, const char* token_end, T* out) {
  const char* q = SkipPlus(p, token_end);
  const auto [ptr, ec] = std::from_chars(q, token_end, *out);
  if (ec == std::errc::result_out_of_range) {
    return Underflow(q, token_end, out) ? NumStatus::kOk : NumStatus::kRange;
  }
  if (ec != std::errc() || ptr != token_end) return NumStatus::kGarbage;
  if (!std::isfinite(*out)) return NumStatus::kNonFinite;
  return NumStatus::kOk;
}

std::string NumProblem(NumStatus status, std::string_view token, const char* what) {
  switch (status) {
    case NumStatus::kRange:
      return fmt::format("{} {} is out of range", what, Quote(token));
    case NumStatus::kNonFinite:
      return fmt::format("{} {} is not finite", what, Quote(token));
    default:
      return fmt::format("{} {} is not a number", what, Quote(token));
  }
}

// ---------------------------------------------------------------------------------------------
// OBJ

class ObjParser {
 public:
  ObjParser(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  TriangleMesh Parse() {
    const char* p = text_.data();
    const char* const end = p + text_.size();
    while (p < end) {
      ++line_;
      const char* eol = static_cast<const char*>(std::memchr(p, '\n', end - p));
      const char* next = eol ? eol + 1 : end;
      if (!eol) eol = end;
      if (eol > p && eol[-1] == '\r') --eol;
      ParseLine(p, eol);
      p = next;
    }
    if (mesh_.vertices.empty()) {
      throw InputError(fmt::format("{}: no vertex ('v') lines: not a mesh", source_));
    }
    if (!has_colors_) mesh_.colors.clear();
    return std::move(mesh_);
  }

 private:
  template <typename... Args>
  [[noreturn]] void Fail(fmt::format_string<Args...> format, Args&&... args) const {
    throw InputError(
        fmt::format("{}:{}: {}", source_, line_, fmt::format(format, std::forward<Args>(args)...)));
  }

  void ParseLine(const char* p, const char* end) {
    p = SkipSpaces(p, end);
    if (p == end || *p == '#') return;
    const char* kw_end = TokenEnd(p, end);
    const std::string_view keyword(p, kw_end - p);
    p = kw_end;
    if (keyword == "v") {
      ParseVertex(p, end);
    } else if (keyword == "f") {
      ParseFace(p, end);
    } else if (keyword == "vt") {
      ParseNumbers(p, end, 1, 3, "texture coordinate");
      ++num_texcoords_;
    } else if (keyword == "vn") {
      ParseNumbers(p, end, 3, 3, "normal");
      ++num_normals_;
    } else if (!std::isalpha(static_cast<unsigned char>(keyword[0]))) {
      // o, g, s, usemtl, mtllib, l, ... are skipped; something that is not a keyword is garbage.
      Fail("unexpected token {} (expected an OBJ statement)", Quote(keyword));
    }
  }

  // Parses between min_count and max_count floats into values_; returns how many.
  int ParseNumbers(const char* p, const char* end, int min_count, int max_count, const char* what) {
    int n = 0;
    while (true) {
      p = SkipSpaces(p, end);
      if (p == end || *p == '#') break;
      const char* tok_end = TokenEnd(p, end);
      if (n == max_count) {
        Fail("{} has more than {} numbers (unexpected {})", what, max_count,
             Quote({p, size_t(tok_end - p)}));
      }
      const NumStatus status = ParseReal(p, tok_end, &values_[n]);
      if (status != NumStatus::kOk) {
        Fail("{}", NumProblem(status, {p, size_t(tok_end - p)}, what));
      }
      ++n;
      p = tok_end;
    }
    if (n < min_count) Fail("{} has {} numbers, expected at least {}", what, n, min_count);
    return n;
  }

  void ParseVertex(const char* p, const char* end) {
    const int n = ParseNumbers(p, end, 3, 6, "vertex coordinate");
    if (n != 3 && n != 6) Fail("vertex has {} numbers, expected 3 (x y z) or 6 (x y z r g b)", n);
    const bool colored = n == 6;
    if (mesh_.vertices.empty()) {
      has_colors_ = colored;
    } else if (colored != has_colors_) {
      Fail("vertex {} {} colours but the first vertex {}", mesh_.vertices.size() + 1,
           colored ? "has" : "has no", colored ? "has none" : "has them");
    }
    if (mesh_.vertices.size() >= kMaxMeshVertices) {
      Fail("more than {} vertices: refusing to read", kMaxMeshVertices);
    }
    mesh_.vertices.emplace_back(values_[0], values_[1], values_[2]);
    if (colored) mesh_.colors.emplace_back(values_[3], values_[4], values_[5]);
  }

  // Resolves one OBJ index (1-based, or negative = relative to the current count).
  uint32_t ResolveIndex(std::string_view token, size_t count, const char* what,
                        const char* plural) {
    int64_t value = 0;
    const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
    if (ec == std::errc::result_out_of_range)
      Fail("{} index {} is out of range", what, Quote(token));
    if (ec != std::errc() || ptr != token.data() + token.size()) {
      Fail("{} index {} is not an integer", what, Quote(token));
    }
    if (value == 0) Fail("{} index 0 is invalid (OBJ indices start at 1)", what);
    const int64_t resolved = value > 0 ? value - 1 : static_cast<int64_t>(count) + value;
    if (resolved < 0 || resolved >= static_cast<int64_t>(count)) {
      Fail("{} index {} is out of range: {} {} are defined before this line", what, value, count,
           plural);
    }
    return static_cast<uint32_t>(resolved);
  }

  void ParseFace(const char* p, const char* end) {
    corners_.clear();
    while (true) {
      p = SkipSpaces(p, end);
      if (p == end || *p == '#') break;
      const char* tok_end = TokenEnd(p, end);
      const std::string_view token(p, tok_end - p);
      // a, a/b, a//c, a/b/c
      const size_t s1 = token.find('/');
      const std::string_view v = token.substr(0, s1);
      if (v.empty()) Fail("face corner {} has no vertex index", Quote(token));
      corners_.push_back(ResolveIndex(v, mesh_.vertices.size(), "vertex", "vertices"));
      if (s1 != std::string_view::npos) {
        const std::string_view rest = token.substr(s1 + 1);
        const size_t s2 = rest.find('/');
        const std::string_view vt = rest.substr(0, s2);
        if (!vt.empty())
          ResolveIndex(vt, num_texcoords_, "texture coordinate", "texture coordinates");
        if (s2 != std::string_view::npos) {
          const std::string_view vn = rest.substr(s2 + 1);
          if (vn.empty() || vn.find('/') != std::string_view::npos) {
            Fail("malformed face corner {}", Quote(token));
          }
          ResolveIndex(vn, num_normals_, "normal", "normals");
        } else if (vt.empty()) {
          Fail("malformed face corner {}", Quote(token));  // "a/"
        }
      }
      p = tok_end;
    }
    if (corners_.size() < 3) Fail("face has {} vertices, expected at least 3", corners_.size());
    if (mesh_.triangles.size() + corners_.size() - 2 > kMaxMeshFaces) {
      Fail("more than {} triangles: refusing to read", kMaxMeshFaces);
    }
    for (size_t k = 1; k + 1 < corners_.size(); ++k) {
      mesh_.triangles.push_back({corners_[0], corners_[k], corners_[k + 1]});
    }
  }

  std::string_view text_;
  const std::string& source_;
  size_t line_ = 0;
  TriangleMesh mesh_;
  bool has_colors_ = false;
  size_t num_texcoords_ = 0;
  size_t num_normals_ = 0;
  float values_[6] = {};
  std::vector<uint32_t> corners_;
};

// ---------------------------------------------------------------------------------------------
// PLY

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(std::string_view name, PlyType* type) {
  static constexpr std::pair<std::string_view, PlyType> kNames[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [n, t] : kNames) {
    if (n == name) {
      *type = t;
      return true;
    }
  }
  return false;
}

size_t PlyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool IsIntegerType(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // value type (element type of a list)
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  size_t line = 0;  // header line
};

// What a property of the vertex / face element means to the mesh.
enum class Role { kSkip, kX, kY, kZ, kRed, kGreen, kBlue, kFaceIndices };

class PlyParser {
 public:
  PlyParser(std::string_view data, const std::string& source) : data_(data), source_(source) {}

  TriangleMesh Parse() {
    ParseHeader();
    AssignRoles();
    if (binary_) {
      ParseBinaryBody();
    } else {
      ParseAsciiBody();
    }
    return std::move(mesh_);
  }

 private:
  template <typename... Args>
  [[noreturn]] void FailLine(size_t line, fmt::format_string<Args...> format,
                             Args&&... args) const {
    throw InputError(
        fmt::format("{}:{}: {}", source_, line, fmt::format(format, std::forward<Args>(args)...)));
  }
  template <typename... Args>
  [[noreturn]] void FailByte(size_t offset, fmt::format_string<Args...> format,
                             Args&&... args) const {
    throw InputError(fmt::format("{}: byte {}: {}", source_, offset,
                                 fmt::format(format, std::forward<Args>(args)...)));
  }

  static std::vector<std::string_view> SplitWords(std::string_view line) {
    std::vector<std::string_view> words;
    const char* p = line.data();
    const char* end = p + line.size();
    while (true) {
      p = SkipSpaces(p, end);
      if (p == end) break;
      const char* e = TokenEnd(p, end);
      words.emplace_back(p, e - p);
      p = e;
    }
    return words;
  }

  void ParseHeader() {
    size_t pos = 0;
    size_t line = 0;
    bool done = false;
    bool have_format = false;
    constexpr size_t kMaxHeaderBytes = size_t{1} << 20;
    while (!done) {
      if (pos >= data_.size() || pos > kMaxHeaderBytes) {
        FailLine(line + 1, "PLY header has no end_header line");
      }
      ++line;
      size_t eol = data_.find('\n', pos);
      if (eol == std::string_view::npos) FailLine(line, "PLY header has no end_header line");
      std::string_view text = data_.substr(pos, eol - pos);
      pos = eol + 1;
      if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
      if (line == 1) {
        if (text != "ply") FailLine(1, "not a PLY file (first line is not 'ply')");
        continue;
      }
      const std::vector<std::string_view> w = SplitWords(text);
      if (w.empty()) FailLine(line, "empty line in the PLY header");
      if (w[0] == "comment" || w[0] == "obj_info") continue;
      if (w[0] == "format") {
        if (w.size() != 3) FailLine(line, "malformed format line");
        if (w[1] == "ascii") {
          binary_ = false;
        } else if (w[1] == "binary_little_endian") {
          binary_ = true;
        } else if (w[1] == "binary_big_endian") {
          FailLine(line,
                   "binary_big_endian PLY is not supported; convert it to binary_little_endian "
                   "or ascii (e.g. with meshlab or trimesh)");
        } else {
          FailLine(line, "unknown PLY format {}", Quote(w[1]));
        }
        if (w[2] != "1.0") FailLine(line, "unsupported PLY version {}", Quote(w[2]));
        have_format = true;
      } else if (w[0] == "element") {
        if (!have_format) FailLine(line, "element before the format line");
        if (w.size() != 3)
          FailLine(line, "malformed element line (expected 'element <name> <count>')");
        PlyElement element;
        element.name = std::string(w[1]);
        element.line = line;
        const auto [ptr, ec] =
            std::from_chars(w[2].data(), w[2].data() + w[2].size(), element.count);
        if (ec != std::errc() || ptr != w[2].data() + w[2].size()) {
          FailLine(line, "element count {} is not a non-negative integer", Quote(w[2]));
        }
        const uint64_t limit = element.name == "vertex" ? kMaxMeshVertices
                               : element.name == "face" ? kMaxMeshFaces
                                                        : uint64_t{100'000'000};
        if (element.count > limit) {
          FailLine(line, "header announces {} {} elements, more than the limit of {}: refusing",
                   element.count, element.name, limit);
        }
        for (const PlyElement& other : elements_) {
          if (other.name == element.name) FailLine(line, "duplicate element {}", Quote(w[1]));
        }
        elements_.push_back(std::move(element));
      } else if (w[0] == "property") {
        if (elements_.empty()) FailLine(line, "property before any element");
        PlyProperty prop;
        if (w.size() == 5 && w[1] == "list") {
          prop.is_list = true;
          if (!ParsePlyType(w[2], &prop.count_type))
            FailLine(line, "unknown PLY type {}", Quote(w[2]));
          if (!ParsePlyType(w[3], &prop.type)) FailLine(line, "unknown PLY type {}", Quote(w[3]));
          if (!IsIntegerType(prop.count_type))
            FailLine(line, "list count type must be an integer type");
          prop.name = std::string(w[4]);
        } else if (w.size() == 3 && w[1] != "list") {
          if (!ParsePlyType(w[1], &prop.type)) FailLine(line, "unknown PLY type {}", Quote(w[1]));
          prop.name = std::string(w[2]);
        } else {
          FailLine(line, "malformed property line");
        }
        elements_.back().properties.push_back(std::move(prop));
      } else if (w[0] == "end_header") {
        if (w.size() != 1) FailLine(line, "malformed end_header line");
        done = true;
      } else {
        FailLine(line, "unknown PLY header keyword {}", Quote(w[0]));
      }
    }
    if (!have_format) FailLine(line, "PLY header has no format line");
    body_ = pos;
    body_line_ = line + 1;
  }

  void AssignRoles() {
    roles_.resize(elements_.size());
    bool have_vertex = false;
    for (size_t e = 0; e < elements_.size(); ++e) {
      PlyElement& el = elements_[e];
      roles_[e].assign(el.properties.size(), Role::kSkip);
      if (el.name == "vertex") {
        have_vertex = true;
        num_vertices_ = el.count;
        int found[6] = {-1, -1, -1, -1, -1, -1};
        static constexpr const char* kNames[6] = {"x", "y", "z", "red", "green", "blue"};
        for (size_t k = 0; k < el.properties.size(); ++k) {
          for (int r = 0; r < 6; ++r) {
            if (el.properties[k].name == kNames[r]) {
              if (found[r] >= 0) FailLine(el.line, "vertex property {} appears twice", kNames[r]);
              found[r] = static_cast<int>(k);
            }
          }
        }
        for (int r = 0; r < 3; ++r) {
          if (found[r] < 0) FailLine(el.line, "vertex element has no '{}' property", kNames[r]);
          const PlyProperty& prop = el.properties[found[r]];
          if (prop.is_list || IsIntegerType(prop.type)) {
            FailLine(el.line, "vertex property '{}' must be float or double", kNames[r]);
          }
          roles_[e][found[r]] = static_cast<Role>(static_cast<int>(Role::kX) + r);
        }
        if (found[3] >= 0 && found[4] >= 0 && found[5] >= 0) {
          for (int r = 3; r < 6; ++r) {
            const PlyProperty& prop = el.properties[found[r]];
            if (prop.is_list || (prop.type != PlyType::kUint8 && IsIntegerType(prop.type))) {
              FailLine(el.line, "vertex colour '{}' must be uchar, float or double", kNames[r]);
            }
            roles_[e][found[r]] = static_cast<Role>(static_cast<int>(Role::kX) + r);
          }
          has_colors_ = true;
        }
      } else if (el.name == "face") {
        int found = -1;
        for (size_t k = 0; k < el.properties.size(); ++k) {
          const PlyProperty& prop = el.properties[k];
          if (prop.name == "vertex_indices" || prop.name == "vertex_index") {
            if (found >= 0) FailLine(el.line, "face element has two vertex index lists");
            if (!prop.is_list) FailLine(el.line, "face property '{}' must be a list", prop.name);
            if (!IsIntegerType(prop.type)) {
              FailLine(el.line, "face vertex indices must be an integer type");
            }
            found = static_cast<int>(k);
          }
        }
        if (found < 0 && el.count > 0) {
          FailLine(el.line, "face element has no vertex_indices list");
        }
        if (found >= 0) roles_[e][found] = Role::kFaceIndices;
      }
    }
    if (!have_vertex) FailLine(body_line_ - 1, "PLY file has no vertex element");
    if (num_vertices_ == 0) FailLine(body_line_ - 1, "PLY file has no vertices (element vertex 0)");
    mesh_.vertices.reserve(num_vertices_);
    if (has_colors_) mesh_.colors.reserve(num_vertices_);
  }

  // -------- binary --------

  template <typename T>
  T Load(size_t offset) const {
    T value;
    std::memcpy(&value, data_.data() + offset, sizeof(T));
    return value;
  }

  // The `type` field at `offset` as R (exact for every integer type). A floating-point field read
  // as an integer gives 0: the header checks allow only integer types for list counts and indices.
  template <typename R>
  R LoadAs(PlyType type, size_t offset) const {
    switch (type) {
      case PlyType::kInt8:
        return static_cast<R>(Load<int8_t>(offset));
      case PlyType::kUint8:
        return static_cast<R>(Load<uint8_t>(offset));
      case PlyType::kInt16:
        return static_cast<R>(Load<int16_t>(offset));
      case PlyType::kUint16:
        return static_cast<R>(Load<uint16_t>(offset));
      case PlyType::kInt32:
        return static_cast<R>(Load<int32_t>(offset));
      case PlyType::kUint32:
        return static_cast<R>(Load<uint32_t>(offset));
      case PlyType::kFloat32:
        if constexpr (std::is_floating_point_v<R>) return Load<float>(offset);
        return 0;
      case PlyType::kFloat64:
        if constexpr (std::is_floating_point_v<R>) return Load<double>(offset);
        return 0;
    }
    return 0;
  }
  double LoadReal(PlyType type, size_t offset) const { return LoadAs<double>(type, offset); }
  int64_t LoadInt(PlyType type, size_t offset) const { return LoadAs<int64_t>(type, offset); }

  void Need(size_t pos, size_t bytes, const PlyElement& el, uint64_t i) const {
    if (bytes > data_.size() - pos) {
      FailByte(pos, "file ends inside {} {} of {} (truncated: the header announces {})", el.name, i,
               el.count, el.count);
    }
  }

  void ParseBinaryBody() {
    size_t pos = body_;
    for (size_t e = 0; e < elements_.size(); ++e) {
      const PlyElement& el = elements_[e];
      const std::vector<Role>& roles = roles_[e];
      // Minimum bytes per instance (lists of length 0): rejects a truncated file before the
      // element is read, and keeps an absurd count from allocating.
      uint64_t min_size = 0;
      for (const PlyProperty& prop : el.properties) {
        min_size += prop.is_list ? PlyTypeSize(prop.count_type) : PlyTypeSize(prop.type);
      }
      if (min_size * el.count > data_.size() - pos) {
        FailByte(data_.size(),
                 "file is truncated: the header announces {} {} elements of at least {} bytes "
                 "from byte {}, but the file has {} bytes",
                 el.count, el.name, min_size, pos, data_.size());
      }
      const bool is_face = el.name == "face";
      if (is_face) mesh_.triangles.reserve(mesh_.triangles.size() + el.count);
      for (uint64_t i = 0; i < el.count; ++i) {
        float xyz[3] = {0, 0, 0};
        float rgb[3] = {0, 0, 0};
        for (size_t k = 0; k < el.properties.size(); ++k) {
          const PlyProperty& prop = el.properties[k];
          if (!prop.is_list) {
            const size_t size = PlyTypeSize(prop.type);
            Need(pos, size, el, i);
            const Role role = roles[k];
            if (role >= Role::kX && role <= Role::kZ) {
              const double v = LoadReal(prop.type, pos);
              const float f = static_cast<float>(v);
              if (!std::isfinite(f)) {
                FailByte(pos, "vertex {} coordinate {} is not finite ({})", i, prop.name, v);
              }
              xyz[static_cast<int>(role) - static_cast<int>(Role::kX)] = f;
            } else if (role >= Role::kRed && role <= Role::kBlue) {
              double v = LoadReal(prop.type, pos);
              if (prop.type == PlyType::kUint8) v /= 255.0;
              if (!std::isfinite(v)) FailByte(pos, "vertex {} colour is not finite", i);
              rgb[static_cast<int>(role) - static_cast<int>(Role::kRed)] = static_cast<float>(v);
            }
            pos += size;
            continue;
          }
          const size_t count_size = PlyTypeSize(prop.count_type);
          Need(pos, count_size, el, i);
          const int64_t n = LoadInt(prop.count_type, pos);
          const size_t count_pos = pos;
          pos += count_size;
          if (n < 0) FailByte(count_pos, "{} {}: negative list length {}", el.name, i, n);
          const size_t item = PlyTypeSize(prop.type);
          if (static_cast<uint64_t>(n) * item > data_.size() - pos) {
            FailByte(count_pos, "file ends inside {} {} of {} (list of {} entries is truncated)",
                     el.name, i, el.count, n);
          }
          if (roles[k] == Role::kFaceIndices) {
            if (n < 3) FailByte(count_pos, "face {} has {} vertices, expected at least 3", i, n);
            corners_.clear();
            for (int64_t c = 0; c < n; ++c) {
              const int64_t index = LoadInt(prop.type, pos + c * item);
              if (index < 0 || static_cast<uint64_t>(index) >= num_vertices_) {
                FailByte(pos + c * item, "face {} uses vertex {} but there are {} vertices", i,
                         index, num_vertices_);
              }
              corners_.push_back(static_cast<uint32_t>(index));
            }
            AddPolygon(count_pos, true);
          }
          pos += n * item;
        }
        if (el.name == "vertex") {
          mesh_.vertices.emplace_back(xyz[0], xyz[1], xyz[2]);
          if (has_colors_) mesh_.colors.emplace_back(rgb[0], rgb[1], rgb[2]);
        }
      }
    }
    if (pos != data_.size()) {
      FailByte(pos, "{} unexpected bytes after the last element", data_.size() - pos);
    }
  }

  void AddPolygon(size_t where, bool binary) {
    if (mesh_.triangles.size() + corners_.size() - 2 > kMaxMeshFaces) {
      if (binary) FailByte(where, "more than {} triangles: refusing to read", kMaxMeshFaces);
      FailLine(where, "more than {} triangles: refusing to read", kMaxMeshFaces);
    }
    for (size_t k = 1; k + 1 < corners_.size(); ++k) {
      mesh_.triangles.push_back({corners_[0], corners_[k], corners_[k + 1]});
    }
  }

  // -------- ascii --------

  // Next non-blank line of the body, or false at the end of the data.
  bool NextLine(size_t* pos, size_t* line, std::string_view* text) const {
    while (*pos < data_.size()) {
      const size_t eol = data_.find('\n', *pos);
      const size_t stop = eol == std::string_view::npos ? data_.size() : eol;
      std::string_view t = data_.substr(*pos, stop - *pos);
      *pos = eol == std::string_view::npos ? data_.size() : eol + 1;
      ++*line;
      if (!t.empty() && t.back() == '\r') t.remove_suffix(1);
      const char* b = SkipSpaces(t.data(), t.data() + t.size());
      if (b != t.data() + t.size()) {
        *text = t;
        return true;
      }
    }
    return false;
  }

  void ParseAsciiBody() {
    size_t pos = body_;
    size_t line = body_line_ - 1;
    std::string_view text;
    for (size_t e = 0; e < elements_.size(); ++e) {
      const PlyElement& el = elements_[e];
      const std::vector<Role>& roles = roles_[e];
      const bool is_vertex = el.name == "vertex";
      for (uint64_t i = 0; i < el.count; ++i) {
        if (!NextLine(&pos, &line, &text)) {
          FailLine(line, "file ends after {} of {} {} elements (truncated)", i, el.count, el.name);
        }
        const char* p = text.data();
        const char* end = p + text.size();
        auto next_token = [&](const char* what) -> std::string_view {
          p = SkipSpaces(p, end);
          if (p == end) FailLine(line, "{} {}: missing {}", el.name, i, what);
          const char* e2 = TokenEnd(p, end);
          std::string_view tok(p, e2 - p);
          p = e2;
          return tok;
        };
        float xyz[3] = {0, 0, 0};
        float rgb[3] = {0, 0, 0};
        for (size_t k = 0; k < el.properties.size(); ++k) {
          const PlyProperty& prop = el.properties[k];
          const Role role = roles[k];
          if (!prop.is_list) {
            const std::string_view tok = next_token(prop.name.c_str());
            if (role >= Role::kX && role <= Role::kZ) {
              float f = 0;
              NumStatus status;
              if (prop.type == PlyType::kFloat32) {
                status = ParseReal(tok.data(), tok.data() + tok.size(), &f);
              } else {
                double d = 0;
                status = ParseReal(tok.data(), tok.data() + tok.size(), &d);
                f = static_cast<float>(d);
                if (status == NumStatus::kOk && !std::isfinite(f)) status = NumStatus::kRange;
              }
              if (status != NumStatus::kOk) {
                FailLine(line, "vertex {}: {}", i, NumProblem(status, tok, prop.name.c_str()));
              }
              xyz[static_cast<int>(role) - static_cast<int>(Role::kX)] = f;
            } else if (IsIntegerType(prop.type)) {
              const int64_t v = ParseAsciiInt(tok, prop.type, line, el, i, prop.name);
              if (role >= Role::kRed && role <= Role::kBlue) {
                rgb[static_cast<int>(role) - static_cast<int>(Role::kRed)] =
                    static_cast<float>(v / 255.0);
              }
            } else {
              double d = 0;
              const NumStatus status = ParseReal(tok.data(), tok.data() + tok.size(), &d);
              if (status != NumStatus::kOk) {
                FailLine(line, "{} {}: {}", el.name, i, NumProblem(status, tok, prop.name.c_str()));
              }
              if (role >= Role::kRed && role <= Role::kBlue) {
                rgb[static_cast<int>(role) - static_cast<int>(Role::kRed)] = static_cast<float>(d);
              }
            }
            continue;
          }
          const std::string_view count_tok = next_token("list length");
          const int64_t n = ParseAsciiInt(count_tok, prop.count_type, line, el, i, prop.name);
          if (n < 0) FailLine(line, "{} {}: negative list length {}", el.name, i, n);
          if (role == Role::kFaceIndices) {
            if (n < 3) FailLine(line, "face {} has {} vertices, expected at least 3", i, n);
            corners_.clear();
          }
          for (int64_t c = 0; c < n; ++c) {
            const std::string_view tok = next_token("list entry");
            if (IsIntegerType(prop.type)) {
              const int64_t v = ParseAsciiInt(tok, prop.type, line, el, i, prop.name);
              if (role == Role::kFaceIndices) {
                if (v < 0 || static_cast<uint64_t>(v) >= num_vertices_) {
                  FailLine(line, "face {} uses vertex {} but there are {} vertices", i, v,
                           num_vertices_);
                }
                corners_.push_back(static_cast<uint32_t>(v));
              }
            } else {
              double d = 0;
              const NumStatus status = ParseReal(tok.data(), tok.data() + tok.size(), &d);
              if (status != NumStatus::kOk) {
                FailLine(line, "{} {}: {}", el.name, i, NumProblem(status, tok, prop.name.c_str()));
              }
            }
          }
          if (role == Role::kFaceIndices) AddPolygon(line, false);
        }
        p = SkipSpaces(p, end);
        if (p != end) {
          FailLine(line, "{} {}: unexpected extra value {}", el.name, i,
                   Quote({p, size_t(TokenEnd(p, end) - p)}));
        }
        if (is_vertex) {
          mesh_.vertices.emplace_back(xyz[0], xyz[1], xyz[2]);
          if (has_colors_) mesh_.colors.emplace_back(rgb[0], rgb[1], rgb[2]);
        }
      }
    }
    if (NextLine(&pos, &line, &text)) {
      FailLine(line, "unexpected data after the last element: {}", Quote(text));
    }
  }

  int64_t ParseAsciiInt(std::string_view tok, PlyType type, size_t line, const PlyElement& el,
                        uint64_t i, const std::string& name) const {
    int64_t v = 0;
    const char* b = SkipPlus(tok.data(), tok.data() + tok.size());
    const auto [ptr, ec] = std::from_chars(b, tok.data() + tok.size(), v);
    if (ec != std::errc() || ptr != tok.data() + tok.size()) {
      FailLine(line, "{} {}: {} value {} is not an integer", el.name, i, name, Quote(tok));
    }
    int64_t lo = 0, hi = 0;
    switch (type) {
      case PlyType::kInt8:
        lo = INT8_MIN, hi = INT8_MAX;
        break;
      case PlyType::kUint8:
        lo = 0, hi = UINT8_MAX;
        break;
      case PlyType::kInt16:
        lo = INT16_MIN, hi = INT16_MAX;
        break;
      case PlyType::kUint16:
        lo = 0, hi = UINT16_MAX;
        break;
      case PlyType::kInt32:
        lo = INT32_MIN, hi = INT32_MAX;
        break;
      default:
        lo = 0, hi = UINT32_MAX;
        break;
    }
    if (v < lo || v > hi) {
      FailLine(line, "{} {}: {} value {} does not fit its declared type", el.name, i, name, v);
    }
    return v;
  }

  std::string_view data_;
  const std::string& source_;
  bool binary_ = false;
  std::vector<PlyElement> elements_;
  std::vector<std::vector<Role>> roles_;
  size_t body_ = 0;
  size_t body_line_ = 0;
  uint64_t num_vertices_ = 0;
  bool has_colors_ = false;
  TriangleMesh mesh_;
  std::vector<uint32_t> corners_;
};

// ---------------------------------------------------------------------------------------------
// Writing

void WriteBytes(const std::string& path, const void* data, size_t size) {
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file) {
    throw InputError(fmt::format("{}: cannot open for writing: {}", path, std::strerror(errno)));
  }
  if (size > 0 && std::fwrite(data, 1, size, file.get()) != size) {
    throw InputError(fmt::format("{}: write failed: {}", path, std::strerror(errno)));
  }
  std::FILE* raw = file.release();
  if (std::fclose(raw) != 0) {
    throw InputError(fmt::format("{}: write failed: {}", path, std::strerror(errno)));
  }
}

void CheckWritable(const TriangleMesh& mesh, const std::string& path) {
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.vertices.size()) {
    throw std::invalid_argument(fmt::format("{}: mesh has {} colours for {} vertices", path,
                                            mesh.colors.size(), mesh.vertices.size()));
  }
}

}  // namespace

TriangleMesh ParseObj(std::string_view text, const std::string& source_name) {
  return ObjParser(text, source_name).Parse();
}

TriangleMesh ReadObj(const std::string& path) {
  return ParseObj(ReadFileToString(path, kMaxMeshFileBytes), path);
}

TriangleMesh ParsePly(std::string_view data, const std::string& source_name) {
  return PlyParser(data, source_name).Parse();
}

TriangleMesh ReadPly(const std::string& path) {
  return ParsePly(ReadFileToString(path, kMaxMeshFileBytes), path);
}

std::vector<Eigen::Vector3f> ReadMultifaceBin(const std::string& path,
                                              std::optional<uint32_t> expected_vertices) {
  const std::string data = ReadFileToString(path, kMaxMeshVertices * 12);
  if (data.empty()) throw InputError(fmt::format("{}: empty .bin file", path));
  if (data.size() % 12 != 0) {
    throw InputError(fmt::format(
        "{}: byte {}: file size {} is not a multiple of 12 (float32 x, y, z per vertex): truncated",
        path, data.size() - data.size() % 12, data.size()));
  }
  const size_t n = data.size() / 12;
  if (expected_vertices && n != *expected_vertices) {
    throw InputError(fmt::format("{}: has {} vertices ({} bytes), expected {} ({} bytes)", path, n,
                                 data.size(), *expected_vertices, size_t{*expected_vertices} * 12));
  }
  std::vector<Eigen::Vector3f> vertices(n);
  for (size_t i = 0; i < n; ++i) {
    float xyz[3];
    std::memcpy(xyz, data.data() + 12 * i, 12);
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(xyz[k])) {
        throw InputError(fmt::format("{}: byte {}: vertex {} is not finite ({})", path,
                                     12 * i + 4 * k, i, xyz[k]));
      }
    }
    vertices[i] = Eigen::Vector3f(xyz[0], xyz[1], xyz[2]);
  }
  return vertices;
}

TriangleMesh ReadMesh(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".obj") return ReadObj(path);
  if (ext == ".ply") return ReadPly(path);
  throw InputError(
      fmt::format("{}: unsupported mesh format '{}' (expected .obj or .ply)", path, ext));
}

void WriteObj(const std::string& path, const TriangleMesh& mesh) {
  CheckWritable(mesh, path);
  fmt::memory_buffer out;
  const bool colored = !mesh.colors.empty();
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f& v = mesh.vertices[i];
    // "{}" on a float is its shortest representation that parses back to the same float.
    if (colored) {
      const Eigen::Vector3f& c = mesh.colors[i];
      fmt::format_to(std::back_inserter(out), "v {} {} {} {} {} {}\n", v.x(), v.y(), v.z(), c.x(),
                     c.y(), c.z());
    } else {
      fmt::format_to(std::back_inserter(out), "v {} {} {}\n", v.x(), v.y(), v.z());
    }
  }
  for (const Triangle& t : mesh.triangles) {
    fmt::format_to(std::back_inserter(out), "f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  }
  WriteBytes(path, out.data(), out.size());
}

void WritePly(const std::string& path, const TriangleMesh& mesh,
              const std::vector<float>* vertex_scalar, const std::string& scalar_name) {
  CheckWritable(mesh, path);
  if (vertex_scalar && vertex_scalar->size() != mesh.vertices.size()) {
    throw std::invalid_argument(fmt::format("{}: {} scalar values for {} vertices", path,
                                            vertex_scalar->size(), mesh.vertices.size()));
  }
  const bool colored = !mesh.colors.empty();
  std::string header = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment written by ssme\nelement vertex {}\n"
      "property float x\nproperty float y\nproperty float z\n",
      mesh.vertices.size());
  if (colored) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (vertex_scalar) header += fmt::format("property float {}\n", scalar_name);
  header += fmt::format("element face {}\nproperty list uchar int vertex_indices\nend_header\n",
                        mesh.triangles.size());
  std::string data = header;
  const size_t stride = 12 + (colored ? 3 : 0) + (vertex_scalar ? 4 : 0);
  data.reserve(header.size() + stride * mesh.vertices.size() + 13 * mesh.triangles.size());
  auto put = [&data](const void* p, size_t n) { data.append(static_cast<const char*>(p), n); };
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    put(mesh.vertices[i].data(), 12);
    if (colored) {
      // Colours are quantised to uchar (what viewers expect); [0, 1] maps to 0..255.
      for (int k = 0; k < 3; ++k) {
        const float c = std::clamp(mesh.colors[i][k], 0.0f, 1.0f);
        const uint8_t b = static_cast<uint8_t>(std::lround(c * 255.0f));
        put(&b, 1);
      }
    }
    if (vertex_scalar) put(&(*vertex_scalar)[i], 4);
  }
  for (const Triangle& t : mesh.triangles) {
    const uint8_t n = 3;
    put(&n, 1);
    for (uint32_t index : t) {
      const int32_t v = static_cast<int32_t>(index);
      put(&v, 4);
    }
  }
  WriteBytes(path, data.data(), data.size());
}

void WriteMultifaceBin(const std::string& path, const std::vector<Eigen::Vector3f>& vertices) {
  std::vector<float> flat(vertices.size() * 3);
  for (size_t i = 0; i < vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) flat[3 * i + k] = vertices[i][k];
  }
  WriteBytes(path, flat.data(), flat.size() * sizeof(float));
}

}  // namespace ssme
