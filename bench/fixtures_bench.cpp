// SPDX-License-Identifier: GPL-2.0-or-later
// Cost of one orthogonal projection M_O(V, p) (003 eq. (3)) per fixture type; the control tick runs
// at 2 kHz, goals: B-spline curve (cubic, 20 control points) <= 2 us, B-spline surface <= 10 us.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "vsfix/core/random.h"
#include "vsfix/fixtures/fixture.h"

namespace {

using vsfix::fixtures::BSplineCurve;
using vsfix::fixtures::BSplineSurface;
using vsfix::fixtures::Fixture;
using Points = std::vector<Eigen::Vector3d>;

// Query points spread around the fixture (fixed seed), cycled through so branch prediction and
// caches see a realistic mix rather than one repeated point.
std::vector<Eigen::Vector3d> Queries(const Eigen::Vector3d& centre, double half) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-half, half);
  std::vector<Eigen::Vector3d> q;
  for (int i = 0; i < 1024; ++i) q.push_back(centre + vsfix::core::DrawVector<3>(uni, rng));
  return q;
}

void Run(benchmark::State& state, const Fixture& fixture, const Eigen::Vector3d& centre,
         double half) {
  const auto queries = Queries(centre, half);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(vsfix::fixtures::Project(fixture, queries[i]));
    i = (i + 1) & 1023;
  }
}

BSplineCurve Cubic20() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.004, 0.004);
  Points pts;
  for (int i = 0; i < 20; ++i) {
    const double t = i / 19.0;
    pts.emplace_back(0.05 * t + jitter(rng),
                     0.01 * std::sin(4.0 * std::numbers::pi * t) + jitter(rng),
                     0.005 * std::cos(3.0 * std::numbers::pi * t) + jitter(rng));
  }
  return BSplineCurve::UniformClamped(pts, 3);
}

BSplineSurface Bowl() {
  Points pts;
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      const double x = -0.01 + 0.02 * i / 7.0, y = -0.01 + 0.02 * j / 7.0;
      pts.emplace_back(x, y, 50.0 * (x * x + y * y));
    }
  }
  return BSplineSurface::UniformClamped(pts, 8, 8, 3, 3);
}

const Eigen::Vector3d kO = Eigen::Vector3d::Zero();
const Eigen::Vector3d kZ = Eigen::Vector3d::UnitZ();

void BM_Point(benchmark::State& s) { Run(s, vsfix::fixtures::PointFixture(kO), kO, 1e-3); }
void BM_Line(benchmark::State& s) {
  Run(s, vsfix::fixtures::Line(kO, Eigen::Vector3d(1, 2, 3)), kO, 1e-3);
}
void BM_Segment(benchmark::State& s) {
  Run(s, vsfix::fixtures::Segment(kO, Eigen::Vector3d(1e-3, 0, 0)), kO, 1e-3);
}
void BM_Circle(benchmark::State& s) { Run(s, vsfix::fixtures::Circle(kO, kZ, 250e-6), kO, 1e-3); }
void BM_Plane(benchmark::State& s) { Run(s, vsfix::fixtures::Plane(kO, kZ), kO, 1e-3); }
void BM_PlaneSegment(benchmark::State& s) {
  Run(s,
      vsfix::fixtures::PlaneSegment(kO, Eigen::Vector3d(6e-4, 0, 0), Eigen::Vector3d(0, 0, 1e-3)),
      kO, 1e-3);
}
void BM_Sphere(benchmark::State& s) { Run(s, vsfix::fixtures::Sphere(kO, 0.021), kO, 0.03); }
void BM_Cylinder(benchmark::State& s) {
  Run(s, vsfix::fixtures::Cylinder(kO, kZ, 0.01, 0.05), kO, 0.03);
}
void BM_Box(benchmark::State& s) {
  Run(s,
      vsfix::fixtures::Box(Eigen::Vector3d(-1e-3, -1e-3, -1e-3), Eigen::Vector3d(1e-3, 1e-3, 1e-3)),
      kO, 2e-3);
}
void BM_BSplineCurveCubic20(benchmark::State& s) {
  Run(s, Cubic20(), Eigen::Vector3d(0.025, 0.0, 0.0), 0.03);
}
void BM_BSplineSurfaceBowl3x3(benchmark::State& s) {
  Run(s, Bowl(), Eigen::Vector3d(0.0, 0.0, 0.005), 0.015);
}
// Query points within 1 mm of the surface, as in the control tick (the tip follows the fixture).
void BM_BSplineSurfaceBowl3x3Near(benchmark::State& state) {
  const BSplineSurface bowl = Bowl();
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> uni(0.0, 1.0), off(-1e-3, 1e-3);
  std::vector<Eigen::Vector3d> queries;
  for (int i = 0; i < 1024; ++i) {
    const double u = uni(rng), v = uni(rng);
    queries.push_back(bowl.Evaluate(u, v) + off(rng) * bowl.Normal(u, v));
  }
  const Fixture fixture = bowl;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(vsfix::fixtures::Project(fixture, queries[i]));
    i = (i + 1) & 1023;
  }
}
void BM_BSplineCurveCubic20Near(benchmark::State& state) {
  const BSplineCurve curve = Cubic20();
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> uni(0.0, 1.0), off(-1e-3, 1e-3);
  std::vector<Eigen::Vector3d> queries;
  for (int i = 0; i < 1024; ++i) {
    queries.push_back(curve.Evaluate(uni(rng)) + vsfix::core::DrawVector<3>(off, rng));
  }
  const Fixture fixture = curve;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(vsfix::fixtures::Project(fixture, queries[i]));
    i = (i + 1) & 1023;
  }
}
void BM_CompoundBoxCorner(benchmark::State& state) {
  const double side = 600e-6;
  vsfix::fixtures::CompoundFixture box(
      vsfix::fixtures::MakeBoxWalls(kO, Eigen::Vector3d(side, 0, 0), Eigen::Vector3d(side, side, 0),
                                    Eigen::Vector3d(0, side, 0), 2e-3));
  const auto queries = Queries(Eigen::Vector3d(side, 0, 5e-4), 20e-6);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(box.Update(queries[i]));
    i = (i + 1) & 1023;
  }
}

BENCHMARK(BM_Point);
BENCHMARK(BM_Line);
BENCHMARK(BM_Segment);
BENCHMARK(BM_Circle);
BENCHMARK(BM_Plane);
BENCHMARK(BM_PlaneSegment);
BENCHMARK(BM_Sphere);
BENCHMARK(BM_Cylinder);
BENCHMARK(BM_Box);
BENCHMARK(BM_BSplineCurveCubic20);
BENCHMARK(BM_BSplineSurfaceBowl3x3);
BENCHMARK(BM_BSplineCurveCubic20Near);
BENCHMARK(BM_BSplineSurfaceBowl3x3Near);
BENCHMARK(BM_CompoundBoxCorner);

}  // namespace

BENCHMARK_MAIN();
