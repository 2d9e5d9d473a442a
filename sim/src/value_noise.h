// SPDX-License-Identifier: GPL-2.0-or-later
#pragma once

// Seeded procedural texture for the simulated cameras (hand-written: a few lines of hashing that
// no Debian library offers in a seedable, allocation-free form).

#include <cmath>
#include <cstdint>

namespace vsfix::sim::internal {

/// splitmix64: a small, seedable integer hash.
inline std::uint64_t Mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// A value in [0, 1) for the lattice point (ix, iy) of the texture `seed`.
inline double LatticeValue(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
  const std::uint64_t h = Mix(seed ^ Mix(static_cast<std::uint64_t>(ix) * 0x632be59bd9b4e019ULL ^
                                         static_cast<std::uint64_t>(iy)));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

/// Smooth (smoothstep-weighted bilinear) value noise in [0, 1) with lattice spacing cell_m over
/// the plane (x, y), metres.
inline double ValueNoise(double x, double y, double cell_m, std::uint64_t seed) {
  const double gx = x / cell_m;
  const double gy = y / cell_m;
  const double fx = std::floor(gx);
  const double fy = std::floor(gy);
  const auto ix = static_cast<std::int64_t>(fx);
  const auto iy = static_cast<std::int64_t>(fy);
  double tx = gx - fx;
  double ty = gy - fy;
  tx = tx * tx * (3.0 - 2.0 * tx);
  ty = ty * ty * (3.0 - 2.0 * ty);
  const double v00 = LatticeValue(ix, iy, seed);
  const double v10 = LatticeValue(ix + 1, iy, seed);
  const double v01 = LatticeValue(ix, iy + 1, seed);
  const double v11 = LatticeValue(ix + 1, iy + 1, seed);
  return (v00 * (1 - tx) + v10 * tx) * (1 - ty) + (v01 * (1 - tx) + v11 * tx) * ty;
}

}  // namespace vsfix::sim::internal
