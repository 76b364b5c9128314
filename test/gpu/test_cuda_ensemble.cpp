// CUDA ensemble members: batched (one solver over tiles), or sharing the device from threads, each
// solver on its own stream. Skips where no GPU is usable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "../core/test_worlds.hpp"
#include "lava_forecast/cuda/cuda_solver.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "require_gpu.hpp"
#include "scoped_env.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// The summit cone for 120 s with every spread on, viscosity included, sampled every 5 s.
Scene coneScene(Backend backend, int members, int threads, bool batch) {
  Scene s = spreadConeScene(backend, members, 120);
  s.output.monitor_interval = 5;
  s.vents[0].rate_stddev = 0.2;
  s.ensemble.threads = threads;
  s.ensemble.batch = batch;
  s.ensemble.viscosity_log10_stddev = 0.2;
  return s;
}

/// Largest |a - b| over cells where both are finite; +inf where only one is.
double maxDiff(const Grid<float>& a, const Grid<float>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    const float x = a.data[i], y = b.data[i];
    if (std::isnan(x) != std::isnan(y)) return INFINITY;
    if (!std::isnan(x)) m = std::max(m, std::abs(double(x) - double(y)));
  }
  return m;
}

/// n members of the cone run alone (one solver each, on streams) at cfl = diffusion number = 0.05, and at half
/// that step: the reference a batch is held to.
struct AloneAndHalfStep {
  ForecastDriver base;
  EnsembleResult alone, fine;
  AloneAndHalfStep(std::shared_ptr<Terrain> terrain, int n) : base(terrain, scene(n, 0.05)) {
    alone = runEnsemble(base, 120);
    fine = runEnsemble(ForecastDriver(terrain, scene(n, 0.025)), 120);
  }
  static Scene scene(int n, double step) {
    Scene s = coneScene(Backend::Cuda, n, 4, false);
    s.solver.cfl = s.solver.diffusion_number = step;
    return s;
  }
};

/// What a batch of members may change from their runs alone, against each member's time-stepping error (the
/// change from halving its own step): `of_step_error` of it and `plus` more, in L1 of the max thickness. A shared
/// step makes about that error (2, 0.02); a member on its own step changes only the rounding of sums (0.1, 0).
void expectBatchAgreesWithAlone(const EnsembleResult& alone, const EnsembleResult& fine, const EnsembleResult& batch,
                                double of_step_error, double plus) {
  ASSERT_FALSE(alone.batched);
  ASSERT_TRUE(batch.batched);
  std::size_t most_steps = 0;
  for (const ForecastSummary& m : alone.summaries) most_steps = std::max(most_steps, m.steps);
  for (std::size_t k = 0; k < alone.summaries.size(); ++k) {
    const ForecastSummary &a = alone.summaries[k], &b = batch.summaries[k];
    EXPECT_NEAR(b.budget.erupted, a.budget.erupted, 1e-9 * a.budget.erupted) << "member " << k;
    EXPECT_LT(b.budget.relativeError(), 1e-12) << "member " << k;
    const double step_error = relativeL1(alone.members[k].max_thickness, fine.members[k].max_thickness);
    const double batch_error = relativeL1(alone.members[k].max_thickness, batch.members[k].max_thickness);
    std::printf("member %zu: L1 from the run alone %.4f, from halving the step %.4f; area %.0f / %.0f m2\n", k,
                batch_error, step_error, b.inundated_area, a.inundated_area);
    EXPECT_LT(batch_error, of_step_error * step_error + plus) << "member " << k;
    EXPECT_NEAR(b.inundated_area, a.inundated_area, 0.1 * a.inundated_area) << "member " << k;
  }
}

}  // namespace

TEST(CudaEnsemble, ConcurrentMembersGiveWhatMembersOneAfterAnotherGive) {
  // Eight members on eight threads, so that graph captures, launches and copies of different members overlap;
  // each member must come out as it does alone. Before each solver had its own non-blocking stream, two
  // threads failed at once with cudaErrorStreamCaptureInvalidated.
  REQUIRE_GPU();
  const auto terrain = summitCone();
  const ForecastDriver one_base(terrain, coneScene(Backend::Cuda, 8, 1, false));
  const ForecastDriver many_base(terrain, coneScene(Backend::Cuda, 8, 8, false));
  const EnsembleResult one = runEnsemble(one_base, 120);
  const EnsembleResult many = runEnsemble(many_base, 120);
  ASSERT_EQ(one.threads, 1);
  ASSERT_EQ(many.threads, 8);
  ASSERT_FALSE(many.batched);
  for (int k = 0; k < 8; ++k) {
    // The solver is deterministic but for the order of the outflow's atomic sums, which no layer reads.
    EXPECT_EQ(maxDiff(one.members[k].thickness, many.members[k].thickness), 0.0) << "member " << k;
    EXPECT_EQ(maxDiff(one.members[k].arrival_time, many.members[k].arrival_time), 0.0) << "member " << k;
    EXPECT_EQ(one.summaries[k].steps, many.summaries[k].steps) << "member " << k;
  }
  EXPECT_EQ(maxDiff(one.fields.inundation_probability, many.fields.inundation_probability), 0.0);
}

TEST(CudaEnsemble, MembersAgreeWithTheCpuBackendsMembers) {
  // The same draws on either backend (the seed fixes them): the probability maps agree but for members whose
  // margins differ by rounding, i.e. within one member's share at a few cells.
  REQUIRE_GPU();
  const auto terrain = summitCone();
  const ForecastDriver gpu_base(terrain, coneScene(Backend::Cuda, 6, 6, false));
  const ForecastDriver cpu_base(terrain, coneScene(Backend::Cpu, 6, 2, false));
  const EnsembleResult g = runEnsemble(gpu_base, 120);
  const EnsembleResult c = runEnsemble(cpu_base, 120);
  std::size_t cells = 0, differ = 0;
  for (std::size_t i = 0; i < g.fields.inundation_probability.data.size(); ++i) {
    const float a = g.fields.inundation_probability.data[i], b = c.fields.inundation_probability.data[i];
    if (std::isnan(a)) continue;
    cells += a > 0 || b > 0 ? 1 : 0;
    EXPECT_LE(std::abs(a - b), 1.0f / 6.0f + 1e-6f) << "cell " << i;
    differ += a != b ? 1 : 0;
  }
  EXPECT_GT(cells, 20u);
  EXPECT_LE(differ, cells / 10) << differ << " of " << cells << " wet cells differ";
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(g.summaries[k].inundated_area, c.summaries[k].inundated_area, 0.1 * c.summaries[k].inundated_area)
        << "member " << k;
}

/// Eight members of the cone, with the viscosity spread (per-member mobility on the device), in one solver over
/// eight tiles.
EnsembleResult batchOf(std::shared_ptr<Terrain> terrain, const AloneAndHalfStep& ref) {
  Scene s = ref.base.scene();
  s.ensemble.batch = true;
  return runEnsemble(ForecastDriver(std::move(terrain), s), 120);
}

TEST(CudaEnsemble, BatchedMembersAgreeWithMembersRunAlone) {
  // One solver over eight tiles against eight solvers. Each member takes its own stable step, so it takes the
  // steps it takes alone (the rounding of sums in another order may move a step or two) and differs from its
  // run alone by less than its time-stepping error.
  REQUIRE_GPU();
  const auto terrain = summitCone();
  const int n = 8;
  const AloneAndHalfStep ref(terrain, n);
  const EnsembleResult batch = batchOf(terrain, ref);
  EXPECT_EQ(batch.threads, n);
  expectBatchAgreesWithAlone(ref.alone, ref.fine, batch, 0.1, 0.0);
  std::size_t fewest = ~std::size_t{0}, most = 0;
  for (int k = 0; k < n; ++k) {
    const std::size_t a = ref.alone.summaries[k].steps, b = batch.summaries[k].steps;
    std::printf("member %d: %zu steps alone, %zu in the batch\n", k, a, b);
    EXPECT_NEAR(double(b), double(a), 0.02 * a + 2) << "member " << k;
    fewest = std::min(fewest, a);
    most = std::max(most, a);
  }
  ASSERT_GT(most, fewest + fewest / 10) << "the viscosity spread must make the members' steps differ";
}

TEST(CudaEnsemble, MembersSharingTheStepTakeTheMostMobileMembersSteps) {
  // LAVA_CUDA_SHARED_STEP=1: every member steps with the smallest stable step of any, as SolverBatch's CPU
  // stand-in does, so each may differ from its run alone by time-stepping error.
  REQUIRE_GPU();
  const auto terrain = summitCone();
  const int n = 8;
  const AloneAndHalfStep ref(terrain, n);
  const ScopedEnv shared("LAVA_CUDA_SHARED_STEP", "1");
  const EnsembleResult batch = batchOf(terrain, ref);
  expectBatchAgreesWithAlone(ref.alone, ref.fine, batch, 2.0, 0.02);
  std::size_t most_steps = 0;
  for (const ForecastSummary& m : ref.alone.summaries) most_steps = std::max(most_steps, m.steps);
  for (int k = 0; k < n; ++k) {
    EXPECT_GE(batch.summaries[k].steps, most_steps) << "member " << k;
    EXPECT_EQ(batch.summaries[k].steps, batch.summaries[0].steps) << "member " << k;
  }
}

TEST(CudaEnsemble, BatchesSpreadOverDevicesAgreeWithMembersRunAlone) {
  // makeSolverBatch's spreading over GPUs (docs/method.md, "Ensembles"), with both blocks of members on device 0:
  // six members in blocks of 3, each block its own solver stepping on its own.
  REQUIRE_GPU();
  const auto terrain = summitCone();
  const int n = 6;
  const AloneAndHalfStep ref(terrain, n);
  int blocks = 0;
  auto spread = makeSpreadBatch(n, 2, [&](int, int size) {
    ++blocks;
    return makeCudaTiledBatch(size, ref.base.solver().numerics(), 0);
  });
  EXPECT_EQ(blocks, 2);
  expectBatchAgreesWithAlone(ref.alone, ref.fine, runEnsemble(ref.base, 120, {}, {}, spread), 0.1, 0.0);
}

TEST(CudaEnsemble, BatchedRunsTwiceGiveTheSameForecast) {
  // The batch's sums in arbitrary order touch only the reported per-member volumes, never the fields.
  REQUIRE_GPU();
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(Backend::Cuda, 5, 0, true));
  const EnsembleResult a = runEnsemble(base, 120), b = runEnsemble(base, 120);
  ASSERT_TRUE(a.batched);
  EXPECT_EQ(maxDiff(a.fields.inundation_probability, b.fields.inundation_probability), 0.0);
  EXPECT_EQ(maxDiff(a.fields.arrival_p50, b.fields.arrival_p50), 0.0);
  EXPECT_EQ(maxDiff(a.fields.thickness_p90, b.fields.thickness_p90), 0.0);
}

TEST(CudaEnsemble, FoldedStepLimitsGiveTheReducedLimitsForecastToTheBit) {
  // Each member's limits folded into its own slots (Pass::fold) against a reduction a member (memberMinDevice),
  // and, with the step shared, the least of all against CUB's minimum: the same steps, so the same fields.
  REQUIRE_GPU();
  const auto terrain = summitCone();
  const ForecastDriver base(terrain, coneScene(Backend::Cuda, 5, 0, true));
  for (const char* shared : {"", "1"}) {
    const ScopedEnv step("LAVA_CUDA_SHARED_STEP", shared);
    EnsembleResult reduced;
    {
      const ScopedEnv off("LAVA_CUDA_FOLDED_LIMITS", "0");
      reduced = runEnsemble(base, 120);
    }
    const EnsembleResult folded = runEnsemble(base, 120);
    ASSERT_TRUE(folded.batched);
    for (std::size_t k = 0; k < folded.summaries.size(); ++k)
      EXPECT_EQ(folded.summaries[k].steps, reduced.summaries[k].steps) << "member " << k << ", shared " << shared;
    EXPECT_EQ(maxDiff(folded.fields.inundation_probability, reduced.fields.inundation_probability), 0.0) << shared;
    EXPECT_EQ(maxDiff(folded.fields.thickness_p90, reduced.fields.thickness_p90), 0.0) << shared;
    EXPECT_EQ(maxDiff(folded.fields.arrival_p50, reduced.fields.arrival_p50), 0.0) << shared;
  }
}
