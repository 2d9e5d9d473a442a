// SPDX-License-Identifier: GPL-2.0-or-later
// Cost of one attraction primitive (001 eq. 2) and of one fixture-sequence tick (the active
// step's primitives plus the walls); the task board's leader runs at 1 kHz, goal <= 1 us per
// primitive.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "vsfix/core/random.h"
#include "vsfix/fixtures/fixture_sequence.h"

namespace {

using vsfix::fixtures::AttractionFixture;
using vsfix::fixtures::AttractionShell;

const AttractionShell kShell{0.005, 0.015, 4.0};

// Points within 2 cm of the fixture (fixed seed), cycled through so the mix includes the free
// region, the shell and beyond.
std::vector<Eigen::Vector3d> Queries(const Eigen::Vector3d& centre) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-0.02, 0.02);
  std::vector<Eigen::Vector3d> q;
  for (int i = 0; i < 1024; ++i) q.push_back(centre + vsfix::core::DrawVector<3>(uni, rng));
  return q;
}

void Run(benchmark::State& state, const AttractionFixture& fixture, const Eigen::Vector3d& near) {
  const auto queries = Queries(near);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(fixture.Evaluate(queries[i]));
    i = (i + 1) & 1023;
  }
}

void BM_AttractionSphere(benchmark::State& state) {
  Run(state, AttractionFixture::Sphere({0.05, 0.0, 0.005}, kShell), {0.05, 0.0, 0.005});
}
void BM_AttractionCylinder(benchmark::State& state) {
  Run(state, AttractionFixture::Cylinder({0.1, 0.0, 0.0}, {0.1, 0.0, 0.04}, kShell),
      {0.1, 0.0, 0.02});
}
void BM_AttractionTorus(benchmark::State& state) {
  Run(state, AttractionFixture::Torus({0.0, 0.0, 0.03}, {0.0, 0.0, 1.0}, 0.06, kShell),
      {0.06, 0.0, 0.03});
}

// Step 2 of 001 Table I (sphere + cylinder) with the board's top as a wall and the port open.
void BM_SequenceTick(benchmark::State& state) {
  using namespace vsfix::fixtures;
  FixtureSequenceSpec spec;
  spec.walls.push_back(ForbiddenRegion::HalfSpace({0, 0, 0}, {0, 0, 1}, 5000.0));
  spec.steps.push_back({"remove plug",
                        {AttractionFixture::Sphere({0.1, 0, 0.02}, kShell),
                         AttractionFixture::Cylinder({0.1, 0, 0}, {0.1, 0, 0.04}, kShell)},
                        {WallOpening{{0.1, 0, 0}, {0, 0, 1}, 0.004, 0.002}},
                        {StepEventKind::kPlugRemoved, 0, 0.0}});
  FixtureSequence sequence(spec);
  BoardSignals signals;
  signals.port_occupied[0] = true;
  const auto queries = Queries({0.1, 0.0, 0.01});
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sequence.Update(queries[i], signals));
    i = (i + 1) & 1023;
  }
}

BENCHMARK(BM_AttractionSphere);
BENCHMARK(BM_AttractionCylinder);
BENCHMARK(BM_AttractionTorus);
BENCHMARK(BM_SequenceTick);

}  // namespace

BENCHMARK_MAIN();
