// SPDX-License-Identifier: GPL-2.0-or-later
#include "png_header.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <fstream>

namespace vsfix::datasets::internal {
namespace {

constexpr std::array<unsigned char, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 13 + 4;  // signature, length, type, data, CRC

std::uint32_t BigEndian32(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

// CRC-32 as PNG defines it (ISO 3309, polynomial 0xedb88320 reflected), bitwise: 17 bytes only.
std::uint32_t Crc32(const unsigned char* data, std::size_t n) {
  std::uint32_t crc = 0xffffffffu;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc & 1u) ? (crc >> 1) ^ 0xedb88320u : crc >> 1;
  }
  return crc ^ 0xffffffffu;
}

}  // namespace

PngHeader ReadPngHeader(const std::string& path, bool* exists) {
  PngHeader h;
  std::ifstream in(path, std::ios::binary);
  if (exists != nullptr) *exists = static_cast<bool>(in);
  if (!in) {
    h.error = "cannot be opened";
    return h;
  }
  std::array<unsigned char, kHeaderBytes> b{};
  in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(b.size()));
  const auto got = static_cast<std::size_t>(in.gcount());
  if (got < kSignature.size() || !std::equal(kSignature.begin(), kSignature.end(), b.begin())) {
    h.error = "bad PNG signature (not a PNG file)";
    return h;
  }
  if (got < kHeaderBytes) {
    h.error = "file too short for a PNG header (" + std::to_string(got) + " bytes)";
    return h;
  }
  const unsigned char* chunk = b.data() + 8;
  if (BigEndian32(chunk) != 13 || chunk[4] != 'I' || chunk[5] != 'H' || chunk[6] != 'D' ||
      chunk[7] != 'R') {
    h.error = "first chunk is not a 13-byte IHDR";
    return h;
  }
  if (Crc32(chunk + 4, 4 + 13) != BigEndian32(chunk + 8 + 13)) {
    h.error = "IHDR chunk CRC mismatch (corrupt file)";
    return h;
  }
  const std::uint32_t width = BigEndian32(chunk + 8);
  const std::uint32_t height = BigEndian32(chunk + 12);
  if (width == 0 || height == 0 || width > 0x7fffffffu || height > 0x7fffffffu) {
    h.error = "invalid image size in IHDR";
    return h;
  }
  h.width_px = static_cast<int>(width);
  h.height_px = static_cast<int>(height);
  h.bit_depth = chunk[16];
  h.color_type = chunk[17];
  h.ok = true;
  return h;
}

std::string DescribePngFormat(int bit_depth, int color_type) {
  std::string kind;
  switch (color_type) {
    case 0:
      kind = "gray";
      break;
    case 2:
      kind = "RGB";
      break;
    case 3:
      kind = "palette";
      break;
    case 4:
      kind = "gray+alpha";
      break;
    case 6:
      kind = "RGBA";
      break;
    default:
      kind = "colour type " + std::to_string(color_type);
      break;
  }
  return std::to_string(bit_depth) + "-bit " + kind;
}

PngHeader ReadNetpbmHeader(const std::string& path, bool* exists) {
  PngHeader h;
  std::ifstream in(path, std::ios::binary);
  *exists = static_cast<bool>(in);
  if (!in) return h;
  char magic[2] = {0, 0};
  in.read(magic, 2);
  if (!in || magic[0] != 'P' || (magic[1] != '5' && magic[1] != '6')) {
    h.error = "bad netpbm magic (expected binary P5 or P6)";
    return h;
  }
  // Three decimal fields separated by whitespace or '#' comments, then one whitespace byte.
  long long fields[3] = {0, 0, 0};
  for (long long& field : fields) {
    int c = in.get();
    while (c == '#' || std::isspace(c)) {
      if (c == '#') {
        while (c != '\n' && c != EOF) c = in.get();
      }
      c = in.get();
    }
    int digits = 0;
    while (c >= '0' && c <= '9' && digits < 9) {
      field = field * 10 + (c - '0');
      ++digits;
      c = in.get();
    }
    if (digits == 0 || digits == 9 || !std::isspace(c)) {
      h.error = "malformed netpbm header";
      return h;
    }
  }
  if (fields[0] <= 0 || fields[1] <= 0 || fields[2] <= 0 || fields[2] > 65535) {
    h.error = "netpbm width, height and maxval must be > 0 (maxval <= 65535)";
    return h;
  }
  h.width_px = static_cast<int>(fields[0]);
  h.height_px = static_cast<int>(fields[1]);
  h.bit_depth = fields[2] < 256 ? 8 : 16;
  h.color_type = magic[1] == '5' ? 0 : 2;
  const long long pixel_bytes =
      fields[0] * fields[1] * (magic[1] == '5' ? 1 : 3) * (h.bit_depth / 8);
  const std::streamoff header = in.tellg();
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size - header < pixel_bytes) {
    h.error = "truncated: " + std::to_string(size - header) + " bytes of pixels, expected " +
              std::to_string(pixel_bytes);
    return h;
  }
  h.ok = true;
  return h;
}

}  // namespace vsfix::datasets::internal
