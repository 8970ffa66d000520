#include "io/dataset_json.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <set>
#include <unordered_set>

#include "core/error.h"
#include "io/file_io.h"
#include "io/mesh_io.h"

namespace ssme {
namespace {

using Json = nlohmann::ordered_json;

constexpr int64_t kMaxImageSide = 16384;  // protocol 6.5: refuse absurd image sizes

// Where a value sits in a file: "<file>: <json path>: <problem>".
class Where {
 public:
  Where(const std::string& file, std::string path) : file_(&file), path_(std::move(path)) {}

  Where Key(std::string_view key) const {
    return Where(*file_, path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key));
  }
  Where Index(size_t i) const { return Where(*file_, fmt::format("{}[{}]", path_, i)); }
  const std::string& path() const { return path_; }
  const std::string& file() const { return *file_; }

  template <typename... Args>
  [[noreturn]] void Fail(fmt::format_string<Args...> format, Args&&... args) const {
    throw InputError(fmt::format("{}: {}: {}", *file_, path_.empty() ? "(top level)" : path_,
                                 fmt::format(format, std::forward<Args>(args)...)));
  }

 private:
  const std::string* file_;
  std::string path_;
};

const char* TypeName(const Json& j) {
  if (j.is_number_integer()) return "integer";
  if (j.is_number_float()) return "number";
  return j.type_name();
}

const Json& RequireObject(const Json& j, const Where& w) {
  if (!j.is_object()) w.Fail("expected an object, got {}", TypeName(j));
  return j;
}

const Json& RequireArray(const Json& j, const Where& w) {
  if (!j.is_array()) w.Fail("expected an array, got {}", TypeName(j));
  return j;
}

// obj must be an object; returns obj[key] or fails with "<path>.<key>: missing".
const Json& Require(const Json& obj, std::string_view key, const Where& w) {
  const auto it = obj.find(key);
  if (it == obj.end()) w.Key(key).Fail("missing");
  return *it;
}

const Json* Optional(const Json& obj, std::string_view key) {
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

std::string GetString(const Json& j, const Where& w, bool non_empty = true) {
  if (!j.is_string()) w.Fail("expected a string, got {}", TypeName(j));
  std::string s = j.get<std::string>();
  if (non_empty && s.empty()) w.Fail("must not be empty");
  return s;
}

int64_t GetInt(const Json& j, const Where& w, int64_t lo, int64_t hi) {
  if (!j.is_number_integer()) w.Fail("expected an integer, got {}", TypeName(j));
  if (j.is_number_unsigned()) {
    const uint64_t u = j.get<uint64_t>();
    if (u > static_cast<uint64_t>(hi) || static_cast<int64_t>(u) < lo) {
      w.Fail("{} is out of range [{}, {}]", u, lo, hi);
    }
    return static_cast<int64_t>(u);
  }
  const int64_t v = j.get<int64_t>();
  if (v < lo || v > hi) w.Fail("{} is out of range [{}, {}]", v, lo, hi);
  return v;
}

double GetFinite(const Json& j, const Where& w) {
  if (!j.is_number()) w.Fail("expected a number, got {}", TypeName(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) w.Fail("{} is not finite", v);
  return v;
}

std::vector<double> GetNumbers(const Json& j, const Where& w) {
  RequireArray(j, w);
  std::vector<double> out;
  out.reserve(j.size());
  for (size_t i = 0; i < j.size(); ++i) out.push_back(GetFinite(j[i], w.Index(i)));
  return out;
}

Eigen::Matrix3d GetMatrix3(const Json& j, const Where& w) {
  RequireArray(j, w);
  if (j.size() != 3) w.Fail("expected a 3x3 matrix (3 rows), got {} rows", j.size());
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    const std::vector<double> row = GetNumbers(j[r], w.Index(r));
    if (row.size() != 3) w.Index(r).Fail("expected 3 numbers, got {}", row.size());
    for (int c = 0; c < 3; ++c) m(r, c) = row[c];
  }
  return m;
}

void GetImageSize(const Json& obj, const Where& w, int* width, int* height) {
  const Where ws = w.Key("image_size");
  const Json& j = RequireArray(Require(obj, "image_size", w), ws);
  if (j.size() != 2) ws.Fail("expected [width, height], got {} entries", j.size());
  *width = static_cast<int>(GetInt(j[0], ws.Index(0), 1, kMaxImageSide));
  *height = static_cast<int>(GetInt(j[1], ws.Index(1), 1, kMaxImageSide));
}

std::string GetSafeName(const Json& j, const Where& w, const char* what) {
  std::string s = GetString(j, w, false);
  const std::string reason = UnsafeFileNameReason(s);
  if (!reason.empty()) {
    std::string shown = s.size() > 60 ? s.substr(0, 60) + "..." : s;
    for (char& c : shown) {
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
    }
    w.Fail("{} '{}' cannot be used as a file name ({}); outputs must stay inside --out", what,
           shown, reason);
  }
  return s;
}

Json GetOptions(const Json& obj, const Where& w) {
  const Json* options = Optional(obj, "options");
  if (!options) return Json::object();
  RequireObject(*options, w.Key("options"));
  return *options;
}

CameraJson ParseCamera(const Json& j, const Where& w) {
  RequireObject(j, w);
  CameraJson cam;
  cam.K = GetMatrix3(Require(j, "K", w), w.Key("K"));
  cam.R = GetMatrix3(Require(j, "R", w), w.Key("R"));
  const std::vector<double> t = GetNumbers(Require(j, "t", w), w.Key("t"));
  if (t.size() != 3) w.Key("t").Fail("expected 3 numbers, got {}", t.size());
  cam.t = Eigen::Vector3d(t[0], t[1], t[2]);
  if (const Json* dist = Optional(j, "dist")) {
    const std::vector<double> d = GetNumbers(*dist, w.Key("dist"));
    // protocol 1: k1, k2, p1, p2[, k3[, k4, k5, k6]] (OpenCV's 4, 5 and 8 coefficient models).
    if (d.size() != 4 && d.size() != 5 && d.size() != 8) {
      w.Key("dist").Fail("expected 4, 5 or 8 numbers (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got {}",
                         d.size());
    }
    for (size_t k = 0; k < d.size(); ++k) cam.dist.coeffs[k] = d[k];
  }
  // Validate the model here so a bad camera is reported with its JSON path at read time.
  ToPinholeCamera(cam, fmt::format("{}: {}", w.file(), w.path()));
  return cam;
}

uint32_t GetVertexId(const Json& j, const Where& w, uint32_t num_vertices) {
  if (!j.is_number_integer()) w.Fail("expected a vertex id (integer), got {}", TypeName(j));
  if (j.is_number_unsigned()) {
    const uint64_t u = j.get<uint64_t>();
    if (u >= num_vertices) w.Fail("vertex {} is out of range (num_vertices = {})", u, num_vertices);
    return static_cast<uint32_t>(u);
  }
  const int64_t v = j.get<int64_t>();
  if (v < 0 || v >= static_cast<int64_t>(num_vertices)) {
    w.Fail("vertex {} is out of range (num_vertices = {})", v, num_vertices);
  }
  return static_cast<uint32_t>(v);
}

std::array<uint32_t, 3> GetTriple(const Json& j, const Where& w, uint32_t num_vertices) {
  RequireArray(j, w);
  if (j.size() != 3) w.Fail("expected 3 vertex ids, got {}", j.size());
  return {GetVertexId(j[0], w.Index(0), num_vertices), GetVertexId(j[1], w.Index(1), num_vertices),
          GetVertexId(j[2], w.Index(2), num_vertices)};
}

// JSON nesting deeper than this is refused: the protocol 5 files nest at most 4 levels, and code
// that walks values recursively (dump() in error messages, schema checks) must stay within the
// stack.
constexpr size_t kMaxJsonDepth = 64;

// Builds an ordered_json DOM from nlohmann's SAX events. nlohmann's own DOM parser inserts each key
// with ordered_map's linear search, so an object of n keys costs O(n^2): a 2 MB cameras.json with
// 100k frames took minutes. Here a key is appended in O(1) and checked against a hash
// set, so a duplicate key is an InputError instead of a silent last-wins; nesting is bounded.
class DomBuilder {
 public:
  using number_integer_t = Json::number_integer_t;
  using number_unsigned_t = Json::number_unsigned_t;
  using number_float_t = Json::number_float_t;
  using string_t = Json::string_t;
  using binary_t = Json::binary_t;

  DomBuilder(Json* root, const std::string& path, size_t memory_budget)
      : root_(root), path_(&path), memory_budget_(memory_budget) {}

  bool null() { return Put(nullptr); }
  bool boolean(bool value) { return Put(value); }
  bool number_integer(number_integer_t value) { return Put(value); }
  bool number_unsigned(number_unsigned_t value) { return Put(value); }
  bool number_float(number_float_t value, const string_t& /*text*/) { return Put(value); }
  bool string(string_t& value) {
    Charge(kHeapStringBytes + HeapBytes(value.size()));
    return Put(std::move(value));
  }
  bool binary(binary_t& value) {
    Charge(kHeapStringBytes + HeapBytes(value.size()));
    return Put(Json::binary(std::move(value)));
  }
  bool start_object(std::size_t /*size*/) { return Open(Json::object()); }
  bool start_array(std::size_t /*size*/) { return Open(Json::array()); }
  bool end_object() { return Close(); }
  bool end_array() { return Close(); }
  bool key(string_t& key) {
    Level& level = stack_.back();
    // The member slot is charged by Insert; here the key's copies: the hash-set node (freed when
    // the object closes) and the member's own string.
    const size_t key_bytes = HeapBytes(key.size());
    Charge(kKeyNodeBytes + key_bytes + key_bytes);
    level.key_bytes += kKeyNodeBytes + key_bytes;
    if (!level.keys.insert(key).second) {
      std::string shown = key.size() > 60 ? key.substr(0, 60) + "..." : key;
      throw InputError(
          fmt::format("{}: invalid JSON: duplicate key \"{}\" in one object", *path_, shown));
    }
    key_ = std::move(key);
    return true;
  }
  template <class Exception>
  bool parse_error(std::size_t /*position*/, const std::string& /*token*/, const Exception& e) {
    throw e;  // typed (parse_error, out_of_range), so ReadJsonFile can report the position
  }

 private:
  struct Level {
    Json* value;
    std::unordered_set<std::string> keys;  // objects only
    size_t key_bytes = 0;                  // what `keys` holds, as charged
  };

  // An upper bound of what the DOM allocates (glibc malloc: 16-byte chunks with an 8-byte header,
  // 32 bytes at least; std::vector at most doubles its capacity). Charged as the DOM grows; the
  // hash set of an object's keys is released when the object closes.
  static constexpr size_t kArraySlotBytes = 2 * sizeof(Json);
  static constexpr size_t kMemberSlotBytes = 2 * sizeof(Json::object_t::value_type);
  static constexpr size_t kContainerBytes = 64;   // the heap vector behind a json array or object
  static constexpr size_t kHeapStringBytes = 48;  // the heap std::string behind a json string
  static constexpr size_t kKeyNodeBytes = 96;     // hash-set node, string and bucket share
  // Heap bytes of a string of n characters beyond its object (none within the small-string buffer).
  static size_t HeapBytes(size_t n) { return n < 16 ? 0 : ((n + 1 + 8 + 15) / 16) * 16; }

  void Charge(size_t bytes) {
    charged_ += bytes;
    if (charged_ > memory_budget_) {
      throw InputError(fmt::format(
          "{}: invalid JSON: its structure needs more than {} MB of memory to hold (many small "
          "values or containers; the limit is 3 x the file size + 64 MiB, protocol 6.5)",
          *path_, memory_budget_ >> 20));
    }
  }

  // Stores `value` in the open container (or as the root); returns where it now lives. Pointers
  // on the stack stay valid: a container only grows while it is the innermost open one.
  Json* Insert(Json value) {
    if (stack_.empty()) {
      *root_ = std::move(value);
      return root_;
    }
    Json& parent = *stack_.back().value;
    Charge(parent.is_array() ? kArraySlotBytes : kMemberSlotBytes);
    if (parent.is_array()) {
      auto& array = parent.get_ref<Json::array_t&>();
      array.push_back(std::move(value));
      return &array.back();
    }
    auto& object = parent.get_ref<Json::object_t&>();
    object.Json::object_t::Container::emplace_back(std::move(key_), std::move(value));
    return &object.back().second;
  }
  bool Put(Json value) {
    Insert(std::move(value));
    return true;
  }
  bool Open(Json container) {
    if (stack_.size() >= kMaxJsonDepth) {
      throw InputError(
          fmt::format("{}: invalid JSON: nested deeper than {} levels", *path_, kMaxJsonDepth));
    }
    Charge(kContainerBytes);
    Json* value = Insert(std::move(container));
    stack_.push_back(Level{value, {}});
    return true;
  }
  bool Close() {
    charged_ -= stack_.back().key_bytes;
    stack_.pop_back();
    return true;
  }

  Json* root_;
  const std::string* path_;
  size_t memory_budget_;
  size_t charged_ = 0;
  std::vector<Level> stack_;
  std::string key_;
};

void WriteText(const std::string& path, const std::string& text) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) throw InputError(fmt::format("{}: cannot open for writing", path));
  const bool ok = std::fwrite(text.data(), 1, text.size(), file) == text.size();
  if (std::fclose(file) != 0 || !ok) throw InputError(fmt::format("{}: write failed", path));
}

}  // namespace

nlohmann::ordered_json ReadJsonFile(const std::string& path, size_t max_bytes) {
  const std::string text = ReadFileToString(path, max_bytes);
  // nlohmann stops at a NUL byte as at the end of its input, so bytes after one would be ignored.
  if (const size_t nul = text.find('\0'); nul != std::string::npos) {
    throw InputError(fmt::format("{}: byte {}: invalid JSON: a NUL byte", path, nul));
  }
  try {
    Json root;
    DomBuilder builder(&root, path, 3 * text.size() + (size_t{64} << 20));
    Json::sax_parse(text, &builder);
    return root;
  } catch (const Json::parse_error& e) {
    // nlohmann's byte is the 1-based index of the last character read.
    const size_t offset = std::min<size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    size_t line = 1, line_start = 0;
    for (size_t i = 0; i < offset; ++i) {
      if (text[i] == '\n') {
        ++line;
        line_start = i + 1;
      }
    }
    std::string what = e.what();
    if (const size_t p = what.find("parse error"); p != std::string::npos) {
      if (const size_t colon = what.find(": ", p); colon != std::string::npos) {
        what = what.substr(colon + 2);
      }
    }
    throw InputError(
        fmt::format("{}:{}:{}: invalid JSON: {}", path, line, offset - line_start + 1, what));
  } catch (const Json::exception& e) {
    // E.g. out_of_range.406 "number overflow parsing '1e999'", which carries no position.
    std::string what = e.what();
    if (const size_t p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw InputError(fmt::format("{}: invalid JSON: {}", path, what));
  }
}

BenchmarkSpec ReadBenchmarkJson(const std::string& path) {
  const Json root = ReadJsonFile(path, kMaxBenchmarkJsonBytes);
  const Where w(path, "");
  RequireObject(root, w);
  BenchmarkSpec definition;
  definition.name = GetString(Require(root, "name", w), w.Key("name"));
  GetImageSize(root, w, &definition.width, &definition.height);
  // protocol 1.5, 5.3: CD is in millimetres, the only unit; absent means "mm".
  if (const Json* units = Optional(root, "units")) {
    definition.units = GetString(*units, w.Key("units"), false);
    if (definition.units != "mm") {
      w.Key("units").Fail("\"{}\" is not accepted: the only unit is \"mm\" (protocol 5.3)",
                          definition.units);
    }
  }
  definition.topology = GetString(Require(root, "topology", w), w.Key("topology"));
  const Where ws = w.Key("sequences");
  const Json& seqs = RequireArray(Require(root, "sequences", w), ws);
  if (seqs.empty()) ws.Fail("no sequences");
  std::set<std::string> ids;
  for (size_t i = 0; i < seqs.size(); ++i) {
    const Where wi = ws.Index(i);
    const Json& s = RequireObject(seqs[i], wi);
    SequenceSpec seq;
    seq.id = GetSafeName(Require(s, "id", wi), wi.Key("id"), "sequence id");
    if (!ids.insert(seq.id).second) wi.Key("id").Fail("duplicate sequence id '{}'", seq.id);
    // subject and segment are path components of the GT tree (protocol 5).
    seq.subject = GetSafeName(Require(s, "subject", wi), wi.Key("subject"), "subject");
    seq.segment = GetSafeName(Require(s, "segment", wi), wi.Key("segment"), "segment");
    seq.camera = GetString(Require(s, "camera", wi), wi.Key("camera"));
    if (const Json* frames = Optional(s, "frames")) {
      const Where wf = wi.Key("frames");
      RequireArray(*frames, wf);
      if (frames->empty()) wf.Fail("empty frame list (leave the key out to use frame_list.txt)");
      if (frames->size() > kMaxSequenceFrames) {
        wf.Fail("{} frames, more than {}: refusing to read", frames->size(), kMaxSequenceFrames);
      }
      std::set<std::string> seen;
      for (size_t f = 0; f < frames->size(); ++f) {
        std::string frame = GetSafeName((*frames)[f], wf.Index(f), "frame name");
        if (!seen.insert(frame).second) wf.Index(f).Fail("duplicate frame '{}'", frame);
        seq.frames.push_back(std::move(frame));
      }
    }
    definition.sequences.push_back(std::move(seq));
  }
  definition.options = GetOptions(root, w);
  return definition;
}

MethodSpec ReadMethodJson(const std::string& path) {
  const Json root = ReadJsonFile(path, kMaxMethodJsonBytes);
  const Where w(path, "");
  RequireObject(root, w);
  MethodSpec definition;
  definition.name = GetString(Require(root, "name", w), w.Key("name"), false);
  if (const std::string reason = UnsafeDisplayNameReason(definition.name); !reason.empty()) {
    w.Key("name").Fail("method name cannot be used ({})", reason);
  }
  definition.adapter = GetString(Require(root, "adapter", w), w.Key("adapter"));
  definition.topology = GetString(Require(root, "topology", w), w.Key("topology"));
  definition.category = GetString(Require(root, "category", w), w.Key("category"));
  if (definition.category != "single-image" && definition.category != "sequence") {
    w.Key("category")
        .Fail("'{}' is not one of \"single-image\", \"sequence\"", definition.category);
  }
  definition.options = GetOptions(root, w);
  return definition;
}

CamerasFile ReadCamerasJson(const std::string& path) {
  const Json root = ReadJsonFile(path, kMaxCameraJsonBytes);
  const Where w(path, "");
  RequireObject(root, w);
  CamerasFile file;
  GetImageSize(root, w, &file.width, &file.height);
  const Json* camera = Optional(root, "camera");
  const Json* frames = Optional(root, "frames");
  if (camera && frames) w.Fail("has both \"camera\" and \"frames\": give one of them");
  if (!camera && !frames) w.Fail("missing \"camera\" (one for all frames) or \"frames\"");
  if (camera) file.camera = ParseCamera(*camera, w.Key("camera"));
  if (frames) {
    const Where wf = w.Key("frames");
    RequireObject(*frames, wf);
    if (frames->empty()) wf.Fail("no frames");
    if (frames->size() > kMaxSequenceFrames) {
      wf.Fail("{} frames, more than {}: refusing to read", frames->size(), kMaxSequenceFrames);
    }
    for (const auto& [name, value] : frames->items()) {
      const Where wn = wf.Key(name);
      const std::string reason = UnsafeFileNameReason(name);
      if (!reason.empty()) wn.Fail("frame name cannot be used as a file name ({})", reason);
      file.frames.emplace(name, ParseCamera(value, wn));
    }
  }
  return file;
}

Topology ParseTopologyJson(const nlohmann::ordered_json& json, const std::string& source_name) {
  const Where w(source_name, "");
  RequireObject(json, w);
  Topology topo;
  topo.name = GetString(Require(json, "name", w), w.Key("name"));
  topo.num_vertices = static_cast<uint32_t>(
      GetInt(Require(json, "num_vertices", w), w.Key("num_vertices"), 1, kMaxMeshVertices));
  const uint32_t n = topo.num_vertices;

  const Where wr = w.Key("regions");
  const Json& regions = RequireObject(Require(json, "regions", w), wr);
  if (regions.size() > 32) wr.Fail("{} regions, at most 32 are supported", regions.size());
  for (const auto& [name, ids] : regions.items()) {
    const Where wn = wr.Key(name);
    if (name.empty()) wn.Fail("empty region name");
    RequireArray(ids, wn);
    std::vector<uint32_t> vertices;
    vertices.reserve(ids.size());
    for (size_t i = 0; i < ids.size(); ++i) vertices.push_back(GetVertexId(ids[i], wn.Index(i), n));
    topo.region_names.push_back(name);
    topo.region_vertices.push_back(std::move(vertices));
  }

  if (const Json* kps = Optional(json, "keypoints7")) {
    const Where wk = w.Key("keypoints7");
    RequireArray(*kps, wk);
    if (kps->size() != kNumKeypoints) {
      wk.Fail("expected exactly {} keypoints (NoW order), got {}", kNumKeypoints, kps->size());
    }
    for (size_t i = 0; i < kps->size(); ++i) {
      const Where wi = wk.Index(i);
      const Json& kp = RequireObject((*kps)[i], wi);
      SurfacePoint point;
      const Json* vertex = Optional(kp, "vertex");
      const Json* triangle = Optional(kp, "triangle");
      const Json* bary = Optional(kp, "bary");
      if (vertex) {
        if (triangle || bary)
          wi.Fail("give either \"vertex\" or \"triangle\" + \"bary\", not both");
        const uint32_t v = GetVertexId(*vertex, wi.Key("vertex"), n);
        point.vertices = {v, v, v};
        point.bary = {1, 0, 0};
      } else {
        if (!triangle || !bary) {
          wi.Fail(
              "expected {{\"vertex\": i}} or {{\"triangle\": [a, b, c], \"bary\": [w0, w1, w2]}}");
        }
        point.vertices = GetTriple(*triangle, wi.Key("triangle"), n);
        const std::vector<double> b = GetNumbers(*bary, wi.Key("bary"));
        if (b.size() != 3) wi.Key("bary").Fail("expected 3 weights, got {}", b.size());
        const double sum = b[0] + b[1] + b[2];
        if (std::abs(sum - 1.0) > 1e-6) {
          wi.Key("bary").Fail("weights sum to {} (must be 1 within 1e-6)", sum);
        }
        point.bary = {b[0], b[1], b[2]};
      }
      topo.keypoints7.push_back(point);
    }
  }

  if (const Json* tris = Optional(json, "triangles")) {
    const Where wt = w.Key("triangles");
    RequireArray(*tris, wt);
    if (tris->size() > kMaxMeshFaces) wt.Fail("more than {} triangles", kMaxMeshFaces);
    std::vector<Triangle> triangles;
    triangles.reserve(tris->size());
    for (size_t i = 0; i < tris->size(); ++i) {
      triangles.push_back(GetTriple((*tris)[i], wt.Index(i), n));
    }
    topo.triangles = std::move(triangles);
  }
  return topo;
}

Topology ReadTopologyJson(const std::string& path) {
  return ParseTopologyJson(ReadJsonFile(path, kMaxTopologyJsonBytes), path);
}

std::string TopologyJsonText(const Topology& topology) {
  // One key per line, arrays compact: region lists have thousands of ids.
  std::string out = "{\n";
  fmt::format_to(std::back_inserter(out), "  \"name\": {},\n  \"num_vertices\": {},\n",
                 Json(topology.name).dump(), topology.num_vertices);
  out += "  \"regions\": {";
  for (size_t r = 0; r < topology.region_names.size(); ++r) {
    fmt::format_to(std::back_inserter(out), "{}\n    {}: {}", r ? "," : "",
                   Json(topology.region_names[r]).dump(), Json(topology.region_vertices[r]).dump());
  }
  out += topology.region_names.empty() ? "}" : "\n  }";
  if (!topology.keypoints7.empty()) {
    out += ",\n  \"keypoints7\": [";
    for (size_t i = 0; i < topology.keypoints7.size(); ++i) {
      const SurfacePoint& p = topology.keypoints7[i];
      Json kp = Json::object();
      const bool is_vertex = p.vertices[0] == p.vertices[1] && p.vertices[1] == p.vertices[2] &&
                             p.bary[0] == 1.0 && p.bary[1] == 0.0 && p.bary[2] == 0.0;
      if (is_vertex) {
        kp["vertex"] = p.vertices[0];
      } else {
        kp["triangle"] = p.vertices;
        kp["bary"] = p.bary;
      }
      fmt::format_to(std::back_inserter(out), "{}\n    {}", i ? "," : "", kp.dump());
    }
    out += "\n  ]";
  }
  if (topology.triangles)
    fmt::format_to(std::back_inserter(out), ",\n  \"triangles\": {}",
                   Json(*topology.triangles).dump());
  out += "\n}\n";
  return out;
}

void WriteTopologyJson(const std::string& path, const Topology& topology) {
  WriteText(path, TopologyJsonText(topology));
}

PinholeCamera ToPinholeCamera(const CameraJson& camera, const std::string& where) {
  const Eigen::Matrix3d& K = camera.K;
  auto fail = [&where](const std::string& problem) {
    throw InputError(fmt::format("{}: {}", where, problem));
  };
  if (!K.allFinite() || !camera.R.allFinite() || !camera.t.allFinite()) {
    fail("camera has non-finite numbers");
  }
  for (double c : camera.dist.coeffs) {
    if (!std::isfinite(c)) fail("distortion has non-finite numbers");
  }
  if (K(0, 1) != 0.0) {
    fail(fmt::format("K has non-zero skew K[0][1] = {} (OpenCV's model has none, protocol 5)",
                     K(0, 1)));
  }
  if (K(1, 0) != 0.0) fail(fmt::format("K[1][0] = {} must be 0", K(1, 0)));
  if (K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0) {
    fail(fmt::format("third row of K is [{}, {}, {}], expected [0, 0, 1]", K(2, 0), K(2, 1),
                     K(2, 2)));
  }
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0)) {
    fail(fmt::format("focal lengths must be positive (fx = {}, fy = {})", K(0, 0), K(1, 1)));
  }
  const double ortho = (camera.R.transpose() * camera.R - Eigen::Matrix3d::Identity()).norm();
  const double det = camera.R.determinant();
  if (ortho > 1e-4 || det < 0) {
    fail(fmt::format("R is not a rotation (|R^T R - I| = {:.3g}, det R = {:.6g})", ortho, det));
  }
  PinholeCamera cam;
  cam.fx = K(0, 0);
  cam.fy = K(1, 1);
  cam.cx = K(0, 2);
  cam.cy = K(1, 2);
  cam.distortion = camera.dist;
  cam.cam_from_world.rotation = camera.R;
  cam.cam_from_world.translation = camera.t;
  if (const std::string problem = CameraRangeProblem(cam); !problem.empty()) {
    fail(fmt::format("camera out of range: {} (protocol 1.6)", problem));
  }
  return cam;
}

}  // namespace ssme
