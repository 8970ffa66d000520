#include "benchmark/result_codec.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <stdexcept>

#include "core/error.h"

namespace ssme {
namespace {

const ordered_json& Field(const ordered_json& json, const std::string& key,
                          const std::string& where) {
  if (!json.is_object()) throw InputError(fmt::format("{}: expected a JSON object", where));
  auto it = json.find(key);
  if (it == json.end()) throw InputError(fmt::format("{}: missing field \"{}\"", where, key));
  return *it;
}

std::string Path(const std::string& where, const std::string& key) {
  return fmt::format("{}.{}", where, key);
}

double ToNumber(const ordered_json& value, const std::string& where) {
  if (!value.is_number()) throw InputError(fmt::format("{}: expected a number", where));
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw InputError(fmt::format("{}: not a finite number", where));
  return x;
}

double GetNumber(const ordered_json& json, const std::string& key, const std::string& where) {
  return ToNumber(Field(json, key, where), Path(where, key));
}

std::optional<double> ToOptionalNumber(const ordered_json& value, const std::string& where) {
  if (value.is_null()) return std::nullopt;
  return ToNumber(value, where);
}

int64_t GetInteger(const ordered_json& json, const std::string& key, const std::string& where) {
  const ordered_json& value = Field(json, key, where);
  if (!value.is_number_integer()) {
    throw InputError(fmt::format("{}: expected an integer", Path(where, key)));
  }
  return value.get<int64_t>();
}

std::string GetString(const ordered_json& json, const std::string& key, const std::string& where) {
  const ordered_json& value = Field(json, key, where);
  if (!value.is_string()) throw InputError(fmt::format("{}: expected a string", Path(where, key)));
  return value.get<std::string>();
}

bool GetBool(const ordered_json& json, const std::string& key, const std::string& where) {
  const ordered_json& value = Field(json, key, where);
  if (!value.is_boolean()) {
    throw InputError(fmt::format("{}: expected true or false", Path(where, key)));
  }
  return value.get<bool>();
}

const ordered_json& GetArray(const ordered_json& json, const std::string& key,
                             const std::string& where) {
  const ordered_json& value = Field(json, key, where);
  if (!value.is_array()) throw InputError(fmt::format("{}: expected an array", Path(where, key)));
  return value;
}

std::vector<std::string> GetStrings(const ordered_json& json, const std::string& key,
                                    const std::string& where) {
  std::vector<std::string> out;
  const ordered_json& array = GetArray(json, key, where);
  for (size_t i = 0; i < array.size(); ++i) {
    if (!array[i].is_string()) {
      throw InputError(fmt::format("{}[{}]: expected a string", Path(where, key), i));
    }
    out.push_back(array[i].get<std::string>());
  }
  return out;
}

// The reason beside a null, or "" when absent.
std::string OptionalReason(const ordered_json& json, const std::string& key,
                           const std::string& where) {
  auto it = json.find(key);
  if (it == json.end()) return "";
  if (!it->is_string()) throw InputError(fmt::format("{}: expected a string", Path(where, key)));
  return it->get<std::string>();
}

}  // namespace

ordered_json FiniteNumber(double value, const std::string& what) {
  if (!std::isfinite(value)) {
    throw std::logic_error(fmt::format("non-finite value {} for {}", value, what));
  }
  return value;
}

ordered_json OptionalNumber(const std::optional<double>& value, const std::string& what) {
  if (!value) return nullptr;
  return FiniteNumber(*value, what);
}

ordered_json RegionToJson(const RegionResult& region, bool summary) {
  ordered_json json = ordered_json::object();
  json["ssme"] = OptionalNumber(region.ssme, region.name + ".ssme");
  if (!region.ssme) json["ssme_reason"] = region.ssme_reason;
  ordered_json ssme_h = ordered_json::array();
  for (const std::optional<double>& value : region.ssme_h) {
    ssme_h.push_back(OptionalNumber(value, region.name + ".ssme_h"));
  }
  json["ssme_h"] = std::move(ssme_h);
  json["windows_used"] = region.windows_used;
  json[summary ? "sequences_per_h" : "frames_per_h"] = region.counts_per_h;
  json["coverage"] = FiniteNumber(region.coverage, region.name + ".coverage");
  if (summary) json["sequences_used"] = region.sequences_used;
  if (region.cd) {
    ordered_json cd = ordered_json::object();
    cd["mean"] = FiniteNumber(region.cd->mean, region.name + ".cd.mean");
    cd["median"] = FiniteNumber(region.cd->median, region.name + ".cd.median");
    cd["std"] = FiniteNumber(region.cd->std, region.name + ".cd.std");
    cd[summary ? "sequences" : "count"] = region.cd->count;
    json["cd"] = std::move(cd);
  } else {
    json["cd"] = nullptr;
    json["cd_reason"] = region.cd_reason;
  }
  return json;
}

RegionResult RegionFromJson(const ordered_json& json, const std::string& name, bool summary,
                            const std::string& where) {
  RegionResult region;
  region.name = name;
  region.ssme = ToOptionalNumber(Field(json, "ssme", where), Path(where, "ssme"));
  if (!region.ssme) region.ssme_reason = OptionalReason(json, "ssme_reason", where);
  const ordered_json& ssme_h = GetArray(json, "ssme_h", where);
  for (size_t h = 0; h < ssme_h.size(); ++h) {
    region.ssme_h.push_back(ToOptionalNumber(ssme_h[h], fmt::format("{}.ssme_h[{}]", where, h)));
  }
  region.windows_used = static_cast<int>(GetInteger(json, "windows_used", where));
  const std::string counts_key = summary ? "sequences_per_h" : "frames_per_h";
  const ordered_json& counts = GetArray(json, counts_key, where);
  for (size_t h = 0; h < counts.size(); ++h) {
    if (!counts[h].is_number_integer()) {
      throw InputError(fmt::format("{}.{}[{}]: expected an integer", where, counts_key, h));
    }
    region.counts_per_h.push_back(counts[h].get<int>());
  }
  region.coverage = GetNumber(json, "coverage", where);
  if (summary) region.sequences_used = static_cast<int>(GetInteger(json, "sequences_used", where));
  const ordered_json& cd = Field(json, "cd", where);
  if (cd.is_null()) {
    region.cd_reason = OptionalReason(json, "cd_reason", where);
  } else {
    const std::string cd_where = Path(where, "cd");
    CdStats values;
    values.mean = GetNumber(cd, "mean", cd_where);
    values.median = GetNumber(cd, "median", cd_where);
    values.std = GetNumber(cd, "std", cd_where);
    values.count = static_cast<uint64_t>(GetInteger(cd, summary ? "sequences" : "count", cd_where));
    region.cd = values;
  }
  return region;
}

ordered_json SequenceToJson(const SequenceResult& sequence,
                            const std::vector<std::string>& region_names, bool embed_images) {
  ordered_json json = ordered_json::object();
  json["id"] = sequence.id;
  json["frames"] = sequence.num_frames;
  json["missing_frames"] = sequence.missing_frames;
  json["unmatched_files"] = sequence.unmatched_files;
  json["warnings"] = sequence.warnings;
  json["head_pose_applied"] = sequence.head_pose_applied;
  json["frame_step"] = sequence.frame_step ? ordered_json(*sequence.frame_step) : nullptr;
  ordered_json gaps = ordered_json::array();
  for (const FrameGap& gap : sequence.frame_gaps) {
    gaps.push_back({{"from", gap.from}, {"to", gap.to}, {"step", gap.step}});
  }
  json["frame_gaps"] = std::move(gaps);
  ordered_json regions = ordered_json::object();
  for (size_t r = 0; r < sequence.regions.size(); ++r) {
    if (r >= region_names.size() || sequence.regions[r].name != region_names[r]) {
      throw std::logic_error(fmt::format("sequence {}: region order differs", sequence.id));
    }
    regions[sequence.regions[r].name] = RegionToJson(sequence.regions[r], false);
  }
  json["regions"] = std::move(regions);
  ordered_json cd_frames = ordered_json::array();
  for (const CdFrameResult& frame : sequence.cd_frames) {
    const std::string what = fmt::format("{} cd frame {}", sequence.id, frame.frame_name);
    const Sim3d& gt_from_pred = frame.gt_from_pred;
    ordered_json f = ordered_json::object();
    f["frame"] = frame.frame_name;
    f["scale"] = FiniteNumber(gt_from_pred.scale, what);
    ordered_json rotation = ordered_json::array();
    for (int i = 0; i < 3; ++i) {
      ordered_json row = ordered_json::array();
      for (int j = 0; j < 3; ++j) row.push_back(FiniteNumber(gt_from_pred.rotation(i, j), what));
      rotation.push_back(std::move(row));
    }
    f["rotation"] = std::move(rotation);
    ordered_json translation = ordered_json::array();
    for (int i = 0; i < 3; ++i)
      translation.push_back(FiniteNumber(gt_from_pred.translation(i), what));
    f["translation"] = std::move(translation);
    f["iterations"] = frame.iterations;
    f["converged"] = frame.converged;
    f["final_msd"] = FiniteNumber(frame.final_msd, what);
    cd_frames.push_back(std::move(f));
  }
  json["cd_frames"] = std::move(cd_frames);
  ordered_json maps = ordered_json::array();
  for (const ErrorMapImage& map : sequence.error_maps) {
    ordered_json m = ordered_json::object();
    m["frame"] = map.frame;
    m["frame_index"] = map.frame_index;
    m["vmax"] = FiniteNumber(map.vmax, "error map vmax");
    if (map.valid_pixels >= 0) m["valid_pixels"] = map.valid_pixels;
    m["file"] = map.file;
    if (embed_images) {
      m["png_base64"] = Base64Encode(map.png);
      // The GT render of the figures (protocol 2.11) travels with the cache only, so results
      // files stay as protocol 5.15 has them.
      if (!map.gt_png.empty()) m["gt_png_base64"] = Base64Encode(map.gt_png);
      if (map.face_box) {
        m["face_box"] = {map.face_box->x0, map.face_box->y0, map.face_box->x1, map.face_box->y1};
      }
    }
    maps.push_back(std::move(m));
  }
  json["error_maps"] = std::move(maps);
  // Protocol 8.4: the breakdowns' segment and view.
  json["segment"] = sequence.segment;
  if (sequence.view) {
    ordered_json view = ordered_json::object();
    view["yaw"] = FiniteNumber(sequence.view->yaw, "view yaw");
    view["pitch"] = FiniteNumber(sequence.view->pitch, "view pitch");
    json["view"] = std::move(view);
  } else {
    json["view"] = nullptr;
    json["view_reason"] = sequence.view_reason;
  }
  return json;
}

SequenceResult SequenceFromJson(const ordered_json& json, const std::string& where) {
  SequenceResult sequence;
  sequence.id = GetString(json, "id", where);
  sequence.num_frames = static_cast<int>(GetInteger(json, "frames", where));
  sequence.missing_frames = GetStrings(json, "missing_frames", where);
  sequence.unmatched_files = GetStrings(json, "unmatched_files", where);
  if (json.contains("warnings")) sequence.warnings = GetStrings(json, "warnings", where);
  // Results written before the head pose and frame spacing rules (protocol 5.5, 5.6) lack these
  // three fields: no head pose, no step, no gaps.
  if (json.contains("head_pose_applied")) {
    sequence.head_pose_applied = GetBool(json, "head_pose_applied", where);
  }
  if (json.contains("frame_step") && !json["frame_step"].is_null()) {
    sequence.frame_step = GetInteger(json, "frame_step", where);
  }
  if (json.contains("frame_gaps")) {
    const ordered_json& gaps = GetArray(json, "frame_gaps", where);
    for (size_t i = 0; i < gaps.size(); ++i) {
      const std::string w = fmt::format("{}.frame_gaps[{}]", where, i);
      FrameGap gap;
      gap.from = GetString(gaps[i], "from", w);
      gap.to = GetString(gaps[i], "to", w);
      gap.step = GetInteger(gaps[i], "step", w);
      sequence.frame_gaps.push_back(std::move(gap));
    }
  }
  const ordered_json& regions = Field(json, "regions", where);
  if (!regions.is_object()) throw InputError(fmt::format("{}.regions: expected an object", where));
  for (auto it = regions.begin(); it != regions.end(); ++it) {
    sequence.regions.push_back(
        RegionFromJson(it.value(), it.key(), false, fmt::format("{}.regions.{}", where, it.key())));
  }
  const ordered_json& cd_frames = GetArray(json, "cd_frames", where);
  for (size_t i = 0; i < cd_frames.size(); ++i) {
    const std::string w = fmt::format("{}.cd_frames[{}]", where, i);
    const ordered_json& f = cd_frames[i];
    CdFrameResult frame;
    frame.frame = -1;
    frame.frame_name = GetString(f, "frame", w);
    frame.gt_from_pred.scale = GetNumber(f, "scale", w);
    const ordered_json& rotation = GetArray(f, "rotation", w);
    const ordered_json& translation = GetArray(f, "translation", w);
    if (rotation.size() != 3 || translation.size() != 3) {
      throw InputError(fmt::format("{}: rotation must be 3x3 and translation 3 numbers", w));
    }
    for (int r = 0; r < 3; ++r) {
      if (!rotation[r].is_array() || rotation[r].size() != 3) {
        throw InputError(fmt::format("{}.rotation[{}]: expected 3 numbers", w, r));
      }
      for (int c = 0; c < 3; ++c) {
        frame.gt_from_pred.rotation(r, c) =
            ToNumber(rotation[r][c], fmt::format("{}.rotation[{}][{}]", w, r, c));
      }
      frame.gt_from_pred.translation(r) =
          ToNumber(translation[r], fmt::format("{}.translation[{}]", w, r));
    }
    frame.iterations = static_cast<int>(GetInteger(f, "iterations", w));
    frame.converged = GetBool(f, "converged", w);
    frame.final_msd = GetNumber(f, "final_msd", w);
    sequence.cd_frames.push_back(frame);
  }
  const ordered_json& maps = GetArray(json, "error_maps", where);
  for (size_t i = 0; i < maps.size(); ++i) {
    const std::string w = fmt::format("{}.error_maps[{}]", where, i);
    ErrorMapImage map;
    map.frame = GetString(maps[i], "frame", w);
    map.frame_index = static_cast<int>(GetInteger(maps[i], "frame_index", w));
    map.vmax = GetNumber(maps[i], "vmax", w);
    if (maps[i].contains("valid_pixels")) {
      map.valid_pixels = GetInteger(maps[i], "valid_pixels", w);
      if (map.valid_pixels < 0) {
        throw InputError(fmt::format("{}.valid_pixels: expected a count >= 0", w));
      }
    }
    map.file = GetString(maps[i], "file", w);
    if (maps[i].contains("png_base64")) {
      map.png = Base64Decode(GetString(maps[i], "png_base64", w), w + ".png_base64");
    }
    if (maps[i].contains("gt_png_base64")) {
      map.gt_png = Base64Decode(GetString(maps[i], "gt_png_base64", w), w + ".gt_png_base64");
    }
    if (maps[i].contains("face_box")) {
      const ordered_json& box = GetArray(maps[i], "face_box", w);
      if (box.size() != 4) throw InputError(fmt::format("{}.face_box: expected 4 integers", w));
      int corner[4];
      for (int k = 0; k < 4; ++k) {
        if (!box[k].is_number_integer()) {
          throw InputError(fmt::format("{}.face_box[{}]: expected an integer", w, k));
        }
        const int64_t value = box[k].get<int64_t>();
        if (value < 0 || value > (int64_t{1} << 20)) {
          throw InputError(fmt::format("{}.face_box[{}]: {} is out of range", w, k, value));
        }
        corner[k] = static_cast<int>(value);
      }
      if (corner[0] < 0 || corner[1] < 0 || corner[2] <= corner[0] || corner[3] <= corner[1]) {
        throw InputError(fmt::format(
            "{}.face_box: expected [x0, y0, x1, y1] with 0 <= x0 < x1, 0 <= y0 < y1", w));
      }
      map.face_box = PixelBox{corner[0], corner[1], corner[2], corner[3]};
    }
    sequence.error_maps.push_back(std::move(map));
  }
  // Absent in results and cache records written before protocol 8.4: no segment, no view.
  if (json.contains("segment")) sequence.segment = GetString(json, "segment", where);
  const auto view = json.find("view");
  if (view != json.end() && !view->is_null()) {
    const std::string w = Path(where, "view");
    sequence.view = SequenceView{GetNumber(*view, "yaw", w), GetNumber(*view, "pitch", w)};
  } else {
    sequence.view_reason = view == json.end() ? "not recorded (written before protocol 8.4)"
                                              : OptionalReason(json, "view_reason", where);
  }
  return sequence;
}

ordered_json MethodToJson(const MethodInfo& method) {
  ordered_json json = ordered_json::object();
  json["name"] = method.name;
  json["category"] = method.category;
  json["adapter"] = method.adapter;
  json["folder"] = method.folder;
  json["id"] = method.id;
  json["temporal_sigma"] = FiniteNumber(method.temporal_sigma, "temporal_sigma");
  return json;
}

MethodInfo MethodFromJson(const ordered_json& json, const std::string& where) {
  MethodInfo method;
  method.name = GetString(json, "name", where);
  method.category = GetString(json, "category", where);
  method.adapter = GetString(json, "adapter", where);
  method.folder = GetString(json, "folder", where);
  method.id = GetString(json, "id", where);
  method.temporal_sigma = GetNumber(json, "temporal_sigma", where);
  return method;
}

ordered_json ConfigToJson(const EvalConfig& config) {
  ordered_json json = ordered_json::object();
  json["windows"] = config.num_windows;
  json["stride"] = config.stride;
  json["min_coverage"] = FiniteNumber(config.min_coverage, "min_coverage");
  json["cd_alignment"] = config.cd_alignment;
  json["cd_every"] = config.cd_every;
  json["strict"] = config.strict;
  json["heatmap_frames"] = config.heatmap_frames;
  // null: each map's own scale (results written before the option existed have no field).
  json["heatmap_max"] = config.heatmap_max > 0
                            ? ordered_json(FiniteNumber(config.heatmap_max, "heatmap_max"))
                            : ordered_json(nullptr);
  // Only when --sequences was given, so that the results of a full run keep their bytes.
  if (!config.sequence_filter.empty()) json["sequence_filter"] = config.sequence_filter;
  json["tool"] = "ssme_eval";
  json["tool_version"] = config.tool_version;
  return json;
}

EvalConfig ConfigFromJson(const ordered_json& json, const std::string& where) {
  EvalConfig config;
  config.num_windows = static_cast<int>(GetInteger(json, "windows", where));
  config.stride = static_cast<int>(GetInteger(json, "stride", where));
  config.min_coverage = GetNumber(json, "min_coverage", where);
  config.cd_alignment = GetString(json, "cd_alignment", where);
  config.cd_every = static_cast<int>(GetInteger(json, "cd_every", where));
  config.strict = GetBool(json, "strict", where);
  const ordered_json& frames = GetArray(json, "heatmap_frames", where);
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i].is_number_integer()) {
      throw InputError(fmt::format("{}.heatmap_frames[{}]: expected an integer", where, i));
    }
    config.heatmap_frames.push_back(frames[i].get<int>());
  }
  if (json.contains("heatmap_max") && !json["heatmap_max"].is_null()) {
    config.heatmap_max = GetNumber(json, "heatmap_max", where);
    if (!(config.heatmap_max > 0)) {
      throw InputError(fmt::format("{}.heatmap_max: expected a number > 0 or null", where));
    }
  }
  if (json.contains("sequence_filter")) {
    const ordered_json& filter = GetArray(json, "sequence_filter", where);
    for (size_t i = 0; i < filter.size(); ++i) {
      if (!filter[i].is_string()) {
        throw InputError(fmt::format("{}.sequence_filter[{}]: expected a string", where, i));
      }
      config.sequence_filter.push_back(filter[i].get<std::string>());
    }
  }
  config.tool_version = GetString(json, "tool_version", where);
  return config;
}

std::string DumpJson(const ordered_json& json, int indent) {
  std::string text = json.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
  if (indent >= 0) text += '\n';
  return text;
}

namespace {
constexpr char kBase64Alphabet[] =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
}

std::string Base64Encode(const std::string& bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (uint32_t(uint8_t(bytes[i])) << 16) |
                       (uint32_t(uint8_t(bytes[i + 1])) << 8) | uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out.push_back(kBase64Alphabet[(v >> (6 * k)) & 63]);
  }
  const size_t rest = bytes.size() - i;
  if (rest > 0) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (rest == 2) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    out.push_back(kBase64Alphabet[(v >> 18) & 63]);
    out.push_back(kBase64Alphabet[(v >> 12) & 63]);
    out.push_back(rest == 2 ? kBase64Alphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

std::string Base64Decode(const std::string& text, const std::string& where) {
  std::array<int, 256> value;
  value.fill(-1);
  for (int k = 0; k < 64; ++k) value[uint8_t(kBase64Alphabet[k])] = k;
  if (text.size() % 4 != 0) {
    throw InputError(
        fmt::format("{}: base64 length {} is not a multiple of 4", where, text.size()));
  }
  std::string out;
  out.reserve(text.size() / 4 * 3);
  for (size_t i = 0; i < text.size(); i += 4) {
    int v[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text[i + k];
      const bool last_block = i + 4 == text.size();
      if (c == '=' && last_block && k >= 2 && (k == 3 || text[i + 3] == '=')) {
        v[k] = 0;
        ++pad;
        continue;
      }
      v[k] = value[uint8_t(c)];
      if (v[k] < 0 || pad > 0) {
        throw InputError(fmt::format("{}: invalid base64 character at offset {}", where, i + k));
      }
    }
    const uint32_t bits =
        (uint32_t(v[0]) << 18) | (uint32_t(v[1]) << 12) | (uint32_t(v[2]) << 6) | uint32_t(v[3]);
    out.push_back(char((bits >> 16) & 0xFF));
    if (pad < 2) out.push_back(char((bits >> 8) & 0xFF));
    if (pad < 1) out.push_back(char(bits & 0xFF));
  }
  return out;
}

}  // namespace ssme
