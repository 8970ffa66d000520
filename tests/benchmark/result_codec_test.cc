#include "benchmark/result_codec.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "benchmark/cache.h"
#include "core/error.h"

using namespace ssme;

TEST_CASE("Base64 matches RFC 4648 test vectors and round-trips bytes") {
  CHECK(Base64Encode("") == "");
  CHECK(Base64Encode("f") == "Zg==");
  CHECK(Base64Encode("fo") == "Zm8=");
  CHECK(Base64Encode("foo") == "Zm9v");
  CHECK(Base64Encode("foob") == "Zm9vYg==");
  CHECK(Base64Encode("fooba") == "Zm9vYmE=");
  CHECK(Base64Encode("foobar") == "Zm9vYmFy");
  std::string bytes;
  for (int i = 0; i < 256; ++i) bytes.push_back(static_cast<char>(i));
  CHECK(Base64Decode(Base64Encode(bytes), "t") == bytes);
  CHECK_THROWS_AS(Base64Decode("Zm9", "t"), InputError);
  CHECK_THROWS_AS(Base64Decode("Zm*v", "t"), InputError);
  CHECK_THROWS_AS(Base64Decode("Z=9v", "t"), InputError);
}

TEST_CASE("Sequence results round-trip through JSON bit-exactly") {
  SequenceResult s;
  s.id = "seq<1>";
  s.num_frames = 3;
  s.missing_frames = {"000002"};
  s.unmatched_files = {"meshes/000009.obj"};
  s.warnings = {"frame gap: 000003 -> 000009 is a step of 6, the usual step is 3"};
  s.head_pose_applied = true;
  s.frame_step = 3;
  s.frame_gaps = {{"000003", "000009", 6}};
  RegionResult face;
  face.name = "face";
  face.ssme = 0.1 + 0.2;  // 0.30000000000000004: needs 17 digits
  face.ssme_h = {1.0 / 3.0, std::nullopt};
  face.windows_used = 1;
  face.counts_per_h = {2, 0};
  face.coverage = 2.0 / 3.0;
  face.cd = CdStats{1e-7, 3.5, 2.0, 42};
  RegionResult ears;
  ears.name = "ears";
  ears.ssme_reason = "not modelled by the prediction";
  ears.ssme_h = {std::nullopt, std::nullopt};
  ears.counts_per_h = {0, 0};
  ears.cd_reason = "not modelled by the prediction";
  s.regions = {face, ears};
  CdFrameResult frame;
  frame.frame_name = "000000";
  frame.gt_from_pred.scale = 1.25;
  frame.gt_from_pred.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  frame.gt_from_pred.translation = {1, 2, 3};
  frame.iterations = 7;
  frame.converged = true;
  frame.final_msd = 0.125;
  s.cd_frames = {frame};
  ErrorMapImage map;
  map.frame = "000001";
  map.frame_index = 1;
  map.vmax = 2.5;
  map.png = std::string("\x89PNG\r\n\x1a\n\0\xff", 10);
  map.file = "error_maps/x/seq_000001.png";
  s.error_maps = {map};

  const ordered_json json = SequenceToJson(s, {"face", "ears"}, true);
  CHECK(json["regions"]["ears"]["ssme"].is_null());
  CHECK(json["regions"]["ears"]["ssme_reason"] == "not modelled by the prediction");
  CHECK(json["regions"]["ears"]["cd"].is_null());
  CHECK(json["regions"]["face"].count("ssme_reason") == 0);
  CHECK(json["regions"]["face"]["ssme_h"][1].is_null());
  const std::string text = DumpJson(json, 1);
  CHECK(text.find("NaN") == std::string::npos);
  CHECK(text.find("0.30000000000000004") != std::string::npos);

  const SequenceResult back = SequenceFromJson(ordered_json::parse(text), "test");
  CHECK(back.id == s.id);
  CHECK(back.missing_frames == s.missing_frames);
  CHECK(back.unmatched_files == s.unmatched_files);
  CHECK(back.warnings == s.warnings);
  CHECK(back.head_pose_applied);
  CHECK(back.frame_step == 3);
  CHECK(back.frame_gaps == s.frame_gaps);
  // protocol 5.15 order: ..., warnings, head_pose_applied, frame_step, frame_gaps, regions, ...,
  // error_maps, segment, view, view_reason
  std::vector<std::string> keys;
  for (const auto& item : json.items()) keys.push_back(item.key());
  CHECK(keys == std::vector<std::string>{"id", "frames", "missing_frames", "unmatched_files",
                                         "warnings", "head_pose_applied", "frame_step",
                                         "frame_gaps", "regions", "cd_frames", "error_maps",
                                         "segment", "view", "view_reason"});
  REQUIRE(back.regions.size() == 2);
  CHECK(*back.regions[0].ssme == *face.ssme);  // exact
  CHECK(*back.regions[0].ssme_h[0] == 1.0 / 3.0);
  CHECK(back.regions[0].coverage == 2.0 / 3.0);
  CHECK(back.regions[0].cd->mean == 1e-7);
  CHECK(back.regions[0].cd->count == 42);
  CHECK(back.regions[1].ssme_reason == ears.ssme_reason);
  CHECK(back.cd_frames[0].frame_name == "000000");
  CHECK(back.cd_frames[0].gt_from_pred.scale == 1.25);
  CHECK(back.cd_frames[0].gt_from_pred.rotation == frame.gt_from_pred.rotation);
  CHECK(back.cd_frames[0].gt_from_pred.translation == frame.gt_from_pred.translation);
  CHECK(back.cd_frames[0].iterations == 7);
  CHECK(back.error_maps[0].png == map.png);
  CHECK(back.error_maps[0].vmax == 2.5);
  // Same bytes again: the serialisation is a fixed point.
  CHECK(DumpJson(SequenceToJson(back, {"face", "ears"}, true), 1) == text);
  // Results files refer to the PNG instead of embedding it.
  CHECK(SequenceToJson(s, {"face", "ears"}, false)["error_maps"][0].count("png_base64") == 0);
}

TEST_CASE("Sequence results without the head pose and frame spacing fields still read") {
  // Results files written before protocol 5.5 / 5.6 were followed.
  const ordered_json old = ordered_json::parse(R"({"id": "s", "frames": 2, "missing_frames": [],
      "unmatched_files": [], "regions": {}, "cd_frames": [], "error_maps": []})");
  const SequenceResult s = SequenceFromJson(old, "old.json: sequences[0]");
  CHECK_FALSE(s.head_pose_applied);
  CHECK_FALSE(s.frame_step);
  CHECK(s.frame_gaps.empty());
  const ordered_json written = SequenceToJson(s, {}, false);
  CHECK(written["head_pose_applied"] == false);
  CHECK(written["frame_step"].is_null());
  CHECK(written["frame_gaps"] == ordered_json::array());
  // Present but mistyped: refused with the JSON path.
  ordered_json bad = old;
  bad["frame_gaps"] = ordered_json::parse(R"([{"from": "1", "to": "3"}])");
  CHECK_THROWS_WITH(SequenceFromJson(bad, "f.json: sequences[0]"),
                    "f.json: sequences[0].frame_gaps[0]: missing field \"step\"");
  bad = old;
  bad["frame_step"] = 1.5;
  CHECK_THROWS_WITH(SequenceFromJson(bad, "f.json: sequences[0]"),
                    "f.json: sequences[0].frame_step: expected an integer");
  bad = old;
  bad["head_pose_applied"] = 1;
  CHECK_THROWS_WITH(SequenceFromJson(bad, "f.json: sequences[0]"),
                    "f.json: sequences[0].head_pose_applied: expected true or false");
}

TEST_CASE("Non-finite numbers never reach a file") {
  RegionResult r;
  r.name = "face";
  r.ssme = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(RegionToJson(r, false), std::logic_error);
  r.ssme = 1;
  r.coverage = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(RegionToJson(r, false), std::logic_error);
}

TEST_CASE("Parsing rejects mistyped fields with the JSON path") {
  ordered_json json = ordered_json::parse(R"({"ssme": "1", "ssme_h": [], "windows_used": 0,
      "frames_per_h": [], "coverage": 1, "cd": null})");
  try {
    RegionFromJson(json, "face", false, "file.json: regions.face");
    FAIL("expected InputError");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) == "file.json: regions.face.ssme: expected a number");
  }
}

TEST_CASE("FNV-1a hash matches the reference values") {
  CHECK(HashHex("") == "cbf29ce484222325");
  CHECK(HashHex("a") == "af63dc4c8601ec8c");
  CHECK(HashHex("foobar") == "85944171f73967e8");
}
