// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

#include <string>

// Cheap PNG check without decoding: the 8-byte signature and the IHDR chunk (the first 33 bytes of
// every PNG file, PNG spec section 5.2 and 11.2.2).

namespace vsfix::datasets::internal {

struct PngHeader {
  bool ok = false;
  std::string error;  ///< why not ok, e.g. "bad PNG signature", "file too short (12 bytes)"
  int width_px = 0;
  int height_px = 0;
  int bit_depth = 0;
  int color_type = 0;  ///< 0 gray, 2 RGB, 3 palette, 4 gray + alpha, 6 RGBA
};

/// Reads and checks the signature and IHDR chunk (length, type, CRC, width/height > 0).
/// `exists` is false when the file cannot be opened.
PngHeader ReadPngHeader(const std::string& path, bool* exists);

/// The same check for a binary netpbm file (P5 grey / P6 RGB: magic, width, height, maxval, and a
/// file long enough for its pixels), in PNG terms (color_type 0 or 2, bit_depth 8 or 16).
/// Written here because no Debian library exposes a header-only netpbm read.
PngHeader ReadNetpbmHeader(const std::string& path, bool* exists);

/// "8-bit gray", "16-bit RGBA", ...
std::string DescribePngFormat(int bit_depth, int color_type);

}  // namespace vsfix::datasets::internal
