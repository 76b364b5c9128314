// The semi-implicit surface step on the GPU against the CPU (docs/method.md, "Semi-implicit surface step"): one
// evaluation particle by particle, and a deep pond to rest. Skips where no GPU is usable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../core/test_worlds.hpp"
#include "lava_forecast/cuda/cuda_solver.hpp"
#include "field_agreement.hpp"
#include "require_gpu.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// RelaxationFloor's basin: a 6 m column released off-centre in z = r^2/4 ponds about 10 m deep.
std::shared_ptr<Terrain> basin() {
  return makeTerrain(60, 60, 1.0, -30.0, -30.0, [](double x, double y) { return (x * x + y * y) / 4.0; });
}
void fillColumn(Solver& s) {
  fillLattice(s, -3, 9, -6, 6, 1.0, 6.0, [](double x, double y) { return (x - 3) * (x - 3) + y * y < 36.0; });
}
Numerics pondNumerics(VelocityModel v, double gain) {
  Numerics n = makeNumerics(1.0, 6.0, v);
  n.relaxation_floor = 0.05;
  n.implicit_gain = gain;
  return n;
}

}  // namespace

class CudaSemiImplicit : public ::testing::TestWithParam<VelocityModel> {};
INSTANTIATE_TEST_SUITE_P(Velocity, CudaSemiImplicit, ::testing::Values(VelocityModel::Green, VelocityModel::Local),
                         [](const auto& info) { return std::string(toString(info.param)); });

TEST_P(CudaSemiImplicit, OneEvaluationMatchesTheCpuParticleByParticle) {
  // From the levelled pond (8 s on the CPU), where advection does not bind: three evaluations, so that the step
  // grows past the explicit limit as on the CPU (kImplicitGrowth; the history restarts with setParticles). The
  // relaxed surface is double on both sides; the Green weights are float32 on the GPU (tolerance as in
  // CudaBothModels.OneEvaluationMatchesTheCpuParticleByParticle). (A collapsing column is no such state: its
  // relaxed surface already slopes where the explicit one is flat, and advection then cuts the step.)
  REQUIRE_GPU();
  auto t = basin();
  KedadryCordonnier2024Cpu cpu(pondNumerics(GetParam(), 40.0), t), ref(pondNumerics(GetParam(), 1.0), t);
  KedadryCordonnier2024Cuda gpu(pondNumerics(GetParam(), 40.0), t);
  fillColumn(cpu);
  cpu.advance(8.0);
  const ParticleSet pond = cpu.particles();
  for (Solver* s : {static_cast<Solver*>(&cpu), static_cast<Solver*>(&ref), static_cast<Solver*>(&gpu)})
    s->setParticles(pond);
  double dt_c = 0, dt_g = 0, dt_e = 0;
  for (int k = 0; k < 3; ++k) {
    dt_c = cpu.computeFields();
    dt_g = gpu.computeFields();
    dt_e = ref.computeFields();
  }
  ASSERT_GT(dt_c, 1.5 * dt_e) << "the third evaluation must be a semi-implicit step";
  const double utol = GetParam() == VelocityModel::Green ? 2e-5 : 1e-8;
  EXPECT_NEAR(dt_g / dt_c, 1.0, utol);
  expectSameFields(cpu.particles(), gpu.particles(), utol);
}

TEST_P(CudaSemiImplicit, DeepPondLevelsAsOnTheCpu) {
  // Lake level within 1% of the 6 m column, roughness within 0.1 m, the step counts within 20% (the pond's
  // particles rearrange chaotically), and no volume lost.
  REQUIRE_GPU();
  auto t = basin();
  KedadryCordonnier2024Cpu cpu(pondNumerics(GetParam(), 40.0), t);
  KedadryCordonnier2024Cuda gpu(pondNumerics(GetParam(), 40.0), t);
  fillColumn(cpu);
  fillColumn(gpu);
  const double V = cpu.residentVolume();
  const StepStats sc = cpu.advance(8.0), sg = gpu.advance(8.0);
  const auto [level_c, rough_c] = surfaceStats(cpu.particles(), *t);
  const auto [level_g, rough_g] = surfaceStats(gpu.particles(), *t);
  std::printf("[ pond ] steps %zu / %zu, level %.3f / %.3f m, roughness %.3f / %.3f m\n", sc.steps, sg.steps,
              level_c, level_g, rough_c, rough_g);
  EXPECT_NEAR(static_cast<double>(sg.steps) / sc.steps, 1.0, 0.2);
  EXPECT_NEAR(level_g, level_c, 0.01 * 6.0);
  EXPECT_NEAR(rough_g, rough_c, 0.1);
  EXPECT_NEAR(gpu.residentVolume() + gpu.outflowVolume(), V, 1e-12 * V);
}
