// Threads on the CPU backend (docs/method.md, "Threads on the CPU"): a step forks OpenMP threads only when its
// pair work pays for the fork, and whether it forks, and over how many threads, changes no bit of the result.
#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {
/// The particles after 2 s of a jittered sheet of 50 x 30 particles (1 m apart, 1 m thick) on a 10% incline, run
/// with `threads` threads.
ParticleSet sheetAfter(int threads, bool* forked = nullptr) {
  auto t = makeTerrain(90, 50, 1.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  Numerics num = makeNumerics(1.0, 1.0);
  num.threads = threads;
  KedadryCordonnier2024Cpu s(num, t);
  fillJitteredLattice(s, 30, 80, 10, 40, 1.0, 1.0, 0.2, 7);
  const StepStats st = s.advance(2.0);
  EXPECT_GT(st.steps, 5u);
  if (forked) *forked = s.forked();
  return s.particles();
}
}  // namespace

TEST(CpuThreads, ThreadCountChangesNoBitOfAForkedStep) {
  // 1500 particles with ~20 neighbours each: well above the fork threshold.
#ifdef _OPENMP
  const int saved = omp_get_max_threads();
#endif
  bool forked = false;
  const ParticleSet one = sheetAfter(1), two = sheetAfter(2, &forked), three = sheetAfter(3);
#ifdef _OPENMP
  omp_set_num_threads(saved);
#endif
  ASSERT_TRUE(forked) << "the sheet must be large enough to fork";
  expectSameParticles(one, two);
  expectSameParticles(one, three);
}

TEST(CpuThreads, ASmallPondStaysOnOneThread) {
  // RelaxationFloor's pond: 113 particles, 1e5 steps; forking each of its loops would cost more than it saves.
  auto t = makeTerrain(60, 60, 1.0, -30.0, -30.0, [](double x, double y) { return (x * x + y * y) / 4.0; });
  KedadryCordonnier2024Cpu s(makeNumerics(1.0, 6.0, VelocityModel::Local), t);
  fillLattice(s, -3, 9, -6, 6, 1.0, 6.0, [](double x, double y) { return (x - 3) * (x - 3) + y * y < 36.0; });
  s.advance(0.05);
  EXPECT_FALSE(s.forked()) << s.particles().size() << " particles";
}
