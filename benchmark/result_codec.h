#pragma once

// Lossless JSON form of the result types (benchmark/results.h), shared by the per-sequence cache
// and the results files (protocol 5, "ssme-results/1"). Doubles are written by nlohmann::json's
// shortest round-trip formatting and parsed back to the same bits, so a result read from the cache
// renders byte-identically to the one computed in memory. A missing value is null with a
// "<field>_reason" string beside it; a non-finite number is a bug and throws std::logic_error
// rather than reaching a file (protocol 5: no NaN).

#include <nlohmann/json.hpp>
#include <string>

#include "benchmark/results.h"

namespace ssme {

using ordered_json = nlohmann::ordered_json;

// A finite double as JSON; std::logic_error naming `what` otherwise.
ordered_json FiniteNumber(double value, const std::string& what);
ordered_json OptionalNumber(const std::optional<double>& value, const std::string& what);

// `summary` selects the summary field names ("sequences_per_h", "sequences_used").
ordered_json RegionToJson(const RegionResult& region, bool summary);
// The parsers throw InputError naming `where` (file and JSON path) for a missing or mistyped field.
RegionResult RegionFromJson(const ordered_json& json, const std::string& name, bool summary,
                            const std::string& where);

// `embed_images`: error maps carry their PNG as base64 ("png_base64"; the cache), with the GT
// render of the figures ("gt_png_base64", "face_box": [x0, y0, x1, y1]; protocol 5.17), or only
// their file path (results files).
ordered_json SequenceToJson(const SequenceResult& sequence,
                            const std::vector<std::string>& region_names, bool embed_images);
SequenceResult SequenceFromJson(const ordered_json& json, const std::string& where);

ordered_json MethodToJson(const MethodInfo& method);
MethodInfo MethodFromJson(const ordered_json& json, const std::string& where);
ordered_json ConfigToJson(const EvalConfig& config);
EvalConfig ConfigFromJson(const ordered_json& json, const std::string& where);

// json.dump(indent) with invalid UTF-8 replaced by U+FFFD (file names from disk may not be UTF-8;
// nlohmann would throw) and a final newline when indent >= 0.
std::string DumpJson(const ordered_json& json, int indent);

// RFC 4648 base64 (with padding). Decode throws InputError naming `where` on a bad character or
// length.
std::string Base64Encode(const std::string& bytes);
std::string Base64Decode(const std::string& text, const std::string& where);

}  // namespace ssme
