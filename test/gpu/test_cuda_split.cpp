// One forecast split by space over CUDA strips (core/split_solver.hpp), with strips on one device standing in
// for GPUs: each strip steps pass by pass and meets the others between the passes, so the split forecast is the
// one-solver forecast but for the order of sums (float32 in the Green convolution), with the same merges, the
// same steps and every cubic metre. Skips where no GPU is usable.
//
// Position tolerances, with why: this world amplifies a perturbation about a thousandfold over its 30 s (on the
// CPU, particles moved by 1e-9 m at the start end 1e-6 m apart, 1.3e-6 m with the thermal viscosity), and float32
// sums taken in another order perturb every step's displacement in its last bits. Measured on an H200: 3e-7 m
// with one strip, 2.2e-5 m with three (thermal). A ghost missing from a pass changes its neighbours' sums by its
// whole share, not in their last bits.
#include <gtest/gtest.h>

#include <cstdio>

#include "../core/test_worlds.hpp"
#include "lava_forecast/core/split_solver.hpp"
#include "lava_forecast/cuda/cuda_solver.hpp"
#include "require_gpu.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// The split and the whole forecast after 30 s of splitIncline's sheet, compared.
void expectSplitAgrees(int strips, bool thermal, double position_tolerance) {
  auto t = splitIncline();
  const Numerics num = splitNumerics(thermal);
  KedadryCordonnier2024Cuda one(num, t);
  SplitSolver split(strips, num, t, makeStripMaker(Backend::Cuda));
  fillSplitSheet(one);
  fillSplitSheet(split);
  const double v0 = one.residentVolume();
  StepStats a_st, b_st;
  for (double t_out : {5.0, 15.0, 30.0}) {
    a_st = one.advance(t_out);
    b_st = split.advance(t_out);
  }
  const ParticleSet a = one.particles(), b = split.particles();
  const double d = a.size() == b.size() ? largestPositionDifference(a, b) : -1.0;
  std::printf("[ cuda split ] %d strips, %s: %zu / %zu particles, %zu / %zu steps, largest position difference "
              "%.2e m\n", strips, thermal ? "thermal" : "isothermal", a.size(), b.size(), a_st.steps, b_st.steps, d);
  EXPECT_EQ(a_st.steps, b_st.steps);
  ASSERT_EQ(a.size(), b.size()) << "the same merges";
  EXPECT_LT(d, position_tolerance);
  EXPECT_NEAR(split.residentVolume() + split.outflowVolume(), v0, 1e-9 * v0);
  EXPECT_NEAR(split.outflowVolume(), one.outflowVolume(), 1e-9 * v0);
}

}  // namespace

TEST(CudaSplit, OneStripAgreesWithTheSolver) {
  // The same kernels launched pass by pass instead of from a graph: the solver's forecast to float32 rounding.
  REQUIRE_GPU();
  expectSplitAgrees(1, false, 1e-5);
}

TEST(CudaSplit, ThreeStripsAgreeWithOneSolver) {
  REQUIRE_GPU();
  expectSplitAgrees(3, false, 1e-4);
  expectSplitAgrees(3, true, 1e-4);
}
