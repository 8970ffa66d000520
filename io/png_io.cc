#include "io/png_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "core/error.h"

namespace ssme {
namespace {

constexpr size_t kHeadBytes = 33;  // signature 8, IHDR length 4, type 4, data 13, CRC 4
constexpr std::array<uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

uint32_t BigEndian32(const uint8_t* p) {
  return uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 | uint32_t{p[3]};
}

// CRC-32 of PNG (ISO 3309, polynomial 0xedb88320, reflected), bitwise: it covers an IHDR or a
// short tEXt chunk, a few dozen bytes.
uint32_t Crc32(const uint8_t* data, size_t size) {
  uint32_t crc = 0xffffffffu;
  for (size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xffffffffu;
}

void AppendBigEndian32(uint32_t value, std::string* out) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<char>(value >> shift));
}

const uint8_t* Bytes(const std::string& text) {
  return reinterpret_cast<const uint8_t*>(text.data());
}

}  // namespace

std::string AddPngText(const std::string& png, const std::string& keyword,
                       const std::string& text) {
  const std::vector<uint8_t> head(png.begin(), png.begin() + std::min(png.size(), kHeadBytes));
  try {
    ParsePngSize(head, "PNG");
  } catch (const InputError& e) {
    throw std::invalid_argument(std::string("AddPngText: ") + e.what());
  }
  const bool keyword_ok = !keyword.empty() && keyword.size() <= 79 && keyword.front() != ' ' &&
                          keyword.back() != ' ' &&
                          std::all_of(keyword.begin(), keyword.end(), [](char c) {
                            const auto u = static_cast<unsigned char>(c);
                            return (u >= 32 && u <= 126) || u >= 161;
                          });
  if (!keyword_ok || text.find('\0') != std::string::npos) {
    throw std::invalid_argument("AddPngText: keyword or text not allowed in a tEXt chunk");
  }
  const std::string body = "tEXt" + keyword + std::string(1, '\0') + text;
  std::string chunk;
  AppendBigEndian32(static_cast<uint32_t>(body.size() - 4), &chunk);
  chunk += body;
  AppendBigEndian32(Crc32(Bytes(body), body.size()), &chunk);
  return png.substr(0, kHeadBytes) + chunk + png.substr(kHeadBytes);
}

std::optional<std::string> FindPngText(const std::string& png, const std::string& keyword) {
  if (png.size() < kHeadBytes || !std::equal(kSignature.begin(), kSignature.end(), Bytes(png))) {
    return std::nullopt;
  }
  for (size_t at = 8; at + 12 <= png.size();) {
    const uint32_t length = BigEndian32(Bytes(png) + at);
    if (length > png.size() - at - 12) return std::nullopt;
    const std::string type = png.substr(at + 4, 4);
    if (type == "IEND") return std::nullopt;
    if (type == "tEXt") {
      const std::string body = png.substr(at + 4, 4 + length);
      const size_t separator = body.find('\0', 4);
      if (Crc32(Bytes(body), body.size()) == BigEndian32(Bytes(png) + at + 8 + length) &&
          separator != std::string::npos && body.compare(4, separator - 4, keyword) == 0 &&
          separator - 4 == keyword.size()) {
        return body.substr(separator + 1);
      }
    }
    at += 12 + length;
  }
  return std::nullopt;
}

PngSize ParsePngSize(const std::vector<uint8_t>& head, const std::string& source_name) {
  if (head.size() < kHeadBytes) {
    throw InputError(fmt::format("{}: {} bytes: too short for a PNG header ({} bytes)", source_name,
                                 head.size(), kHeadBytes));
  }
  for (size_t i = 0; i < kSignature.size(); ++i) {
    if (head[i] != kSignature[i]) {
      throw InputError(fmt::format("{}: not a PNG file (no PNG signature)", source_name));
    }
  }
  const uint8_t* chunk = head.data() + 8;
  if (BigEndian32(chunk) != 13 || chunk[4] != 'I' || chunk[5] != 'H' || chunk[6] != 'D' ||
      chunk[7] != 'R') {
    throw InputError(
        fmt::format("{}: byte 8: the first chunk is not a 13-byte IHDR chunk", source_name));
  }
  if (Crc32(chunk + 4, 17) != BigEndian32(chunk + 21)) {
    throw InputError(fmt::format("{}: byte 29: IHDR CRC mismatch (a damaged file)", source_name));
  }
  const uint32_t width = BigEndian32(chunk + 8), height = BigEndian32(chunk + 12);
  if (width == 0 || height == 0 || width > 0x7fffffffu || height > 0x7fffffffu) {
    throw InputError(
        fmt::format("{}: byte 16: invalid PNG size {} x {}", source_name, width, height));
  }
  return {static_cast<int>(width), static_cast<int>(height)};
}

PngSize ReadPngSize(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open", path));
  std::vector<uint8_t> head(kHeadBytes);
  in.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  return ParsePngSize(head, path);
}

std::vector<uint8_t> EncodeUniformPng(int width, int height, uint8_t level) {
  if (width < 1 || height < 1 || width > 16384 || height > 16384) {
    throw InputError(
        fmt::format("placeholder PNG of {} x {}: sides must be in [1, 16384]", width, height));
  }
  const cv::Mat image(height, width, CV_8UC1, cv::Scalar(level));
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw InputError(fmt::format("cannot encode a {} x {} PNG", width, height));
  }
  return bytes;
}

}  // namespace ssme
