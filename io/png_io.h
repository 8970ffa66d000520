#pragma once

// PNG headers, text metadata and placeholder PNGs. `ssme_eval prepare` (protocol 5.20) takes the
// benchmark's image size from one image per camera; it reads the size from the file's IHDR chunk
// (the first 33 bytes) instead of decoding millions of pixels. The synthetic Multiface-shaped tree
// writes uniform images of the camera's size as stand-ins for the photos.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ssme {

struct PngSize {
  int width = 0, height = 0;
};

// Width and height from the PNG signature and the IHDR chunk, which PNG requires to come first
// (length 13, CRC-32 checked). Throws InputError "<file>: <problem>" when the file cannot be
// read, is shorter than 33 bytes, has no PNG signature, its first chunk is not a valid IHDR, or a
// side is 0 or above 2^31 - 1.
PngSize ReadPngSize(const std::string& path);
PngSize ParsePngSize(const std::vector<uint8_t>& head, const std::string& source_name);

// PNG text metadata (a tEXt chunk of ISO/IEC 15948, 11.3.4.3): the report's GT renders carry the
// face box their figures are cropped to (protocol 2.11), so that a report rebuilt from results
// files crops as the run's did. AddPngText inserts the chunk after IHDR (`keyword`: 1-79
// printable Latin-1 characters; `text` without NUL), std::invalid_argument when `png` has no
// valid header or the keyword or text are not allowed. FindPngText returns the text of the
// first tEXt chunk with `keyword` whose CRC matches, std::nullopt when there is none or the
// chunk structure is broken before it.
std::string AddPngText(const std::string& png, const std::string& keyword, const std::string& text);
std::optional<std::string> FindPngText(const std::string& png, const std::string& keyword);

// A width x height PNG of one 8-bit grey level (a few KB even at 1334 x 2048: it compresses
// well). Throws InputError for a side outside [1, 16384].
std::vector<uint8_t> EncodeUniformPng(int width, int height, uint8_t level);

}  // namespace ssme
