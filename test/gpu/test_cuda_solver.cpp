// The CUDA backend against the CPU backend on the analytic worlds. Every test skips where no GPU is
// usable (the CPU-only CI machine), so this suite is safe to run anywhere.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "../core/test_worlds.hpp"
#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/core/deposit.hpp"
#include "lava_forecast/cuda/cuda_solver.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "field_agreement.hpp"
#include "require_gpu.hpp"
#include "scoped_env.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

Vec2 centroid(const ParticleSet& p) { return {volumeMean(p, p.x), volumeMean(p, p.y)}; }

double maxAbsDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

/// The Huppert disc of test_spreading.cpp (docs/physics.md C1): V = 1000 m3 released as a disc of radius 12 m.
ParticleSet huppertDisc(const Numerics& num, const std::shared_ptr<Terrain>& t, double V) {
  KedadryCordonnier2024Cpu s(num, t);
  const double r0 = 12.0, h0 = V / (M_PI * r0 * r0);
  fillLattice(s, -r0, r0, -r0, r0, 1.0, h0, [&](double x, double y) { return x * x + y * y < r0 * r0; });
  ParticleSet p = s.particles();
  const double scale = V / p.totalVolume();
  for (double& v : p.volume) v *= scale;
  return p;
}

/// A jittered lattice on a tilted plane with a free edge: interior (corrected gradient) and edge particles (the
/// fallback prior) both occur. Three evaluations on both backends (adaptive supports evolve identically), then
/// the fields compared particle by particle. Thickness is fixed point on both sides; gradients are double
/// arithmetic summed in another order (and with FMA on the GPU), so they agree to round-off; the GPU's Green
/// weights are float32 (docs/physics.md B approximations, about 1e-6 relative), so velocities agree to 2e-5 of the
/// largest. `origin` [m] places the map: at UTM coordinates a float position is 0.5 m coarse, so the convolution's
/// float distances must come from offsets within cells, not from the coordinates.
void expectOneEvaluationAsOnTheCpu(VelocityModel model, Vec2 origin = {0.0, 0.0}) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.25, 0.25);
  auto t = makeTerrain(60, 60, 1.0, origin.x, origin.y,
                       [&](double x, double y) { return 0.05 * (x - origin.x) + 0.02 * (y - origin.y); });
  const Numerics num = makeNumerics(1.0, 1.0, model);
  KedadryCordonnier2024Cpu cpu(num, t);
  KedadryCordonnier2024Cuda gpu(num, t);
  std::vector<Vec2> pos;
  std::vector<double> vol;
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 40; ++i)
      if ((i - 20) * (i - 20) + (j - 20) * (j - 20) < 380) {
        pos.push_back({origin.x + 10 + i + 0.5 + jitter(rng), origin.y + 10 + j + 0.5 + jitter(rng)});
        vol.push_back(0.5 + 0.01 * ((i * 7 + j * 3) % 50));
      }
  cpu.addParticles(pos, vol);
  gpu.addParticles(pos, vol);
  double dt_c = 0, dt_g = 0;
  for (int k = 0; k < 3; ++k) {
    dt_c = cpu.computeFields();
    dt_g = gpu.computeFields();
  }
  const double utol = model == VelocityModel::Green ? 2e-5 : 1e-8;
  EXPECT_NEAR(dt_g / dt_c, 1.0, utol);
  expectSameFields(cpu.particles(), gpu.particles(), utol);
}

}  // namespace

TEST(CudaSolver, FactoryGivesTheCudaBackend) {
  REQUIRE_GPU();
  auto t = makeTerrain(10, 10, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  std::string log;
  auto s = makeSolver(Backend::Cuda, makeNumerics(1.0, 1.0), t, &log);
  EXPECT_STREQ(s->name(), "cuda") << log;
  auto a = makeSolver(Backend::Auto, makeNumerics(1.0, 1.0), t, &log);
  EXPECT_STREQ(a->name(), "cuda") << log;
}

class CudaBothModels : public ::testing::TestWithParam<VelocityModel> {};
INSTANTIATE_TEST_SUITE_P(Velocity, CudaBothModels, ::testing::Values(VelocityModel::Green, VelocityModel::Local),
                         [](const auto& info) { return std::string(toString(info.param)); });

TEST_P(CudaBothModels, FlatPeriodicLatticeGivesExactlyZeroVelocity) {
  REQUIRE_GPU();
  auto t = makeTerrain(24, 24, 1.0, 0.0, 0.0, [](double, double) { return 100.0; });
  t->setPeriodic(true, true);
  KedadryCordonnier2024Cuda s(makeNumerics(1.0, 2.0, GetParam()), t);
  fillLattice(s, 0, 24, 0, 24, 1.0, 2.0);
  for (int step = 0; step < 3; ++step) {
    s.computeFields();
    const ParticleSet p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_EQ(p.ux[i], 0.0) << "particle " << i;
      ASSERT_EQ(p.uy[i], 0.0) << "particle " << i;
      ASSERT_EQ(p.h[i], p.h[0]) << "particle " << i;
    }
  }
  ParticleSet before = s.particles();
  s.advance(1.0);
  ParticleSet after = s.particles();
  ASSERT_EQ(before.size(), after.size());
  const auto ib = byPosition(before), ia = byPosition(after);
  for (std::size_t k = 0; k < ib.size(); ++k) {
    EXPECT_EQ(before.x[ib[k]], after.x[ia[k]]);
    EXPECT_EQ(before.y[ib[k]], after.y[ia[k]]);
  }
  EXPECT_EQ(s.time(), 1.0);
}

TEST_P(CudaBothModels, OneEvaluationMatchesTheCpuParticleByParticle) {
  REQUIRE_GPU();
  expectOneEvaluationAsOnTheCpu(GetParam());  // 1200 particles: the solver gives each a group of lanes
}

TEST_P(CudaBothModels, OneEvaluationAtUtmCoordinatesMatchesTheCpu) {
  REQUIRE_GPU();
  expectOneEvaluationAsOnTheCpu(GetParam(), {562000.0, 5120000.0});  // St Helens, UTM zone 10N
}

TEST_P(CudaBothModels, EveryLaneCountMatchesTheCpu) {
  // The neighbour loops split over 1 to 32 threads per particle: the same fields, to the same tolerance.
  REQUIRE_GPU();
  for (const char* lanes : {"1", "2", "8", "32"}) {
    SCOPED_TRACE(std::string("LAVA_CUDA_LANES=") + lanes);
    ScopedEnv fixed("LAVA_CUDA_LANES", lanes);
    expectOneEvaluationAsOnTheCpu(GetParam());
  }
}

TEST(CudaSolver, MalformedOverridesAreRefusedByName) {
  REQUIRE_GPU();
  auto t = makeTerrain(10, 10, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  const std::pair<const char*, const char*> bad[] = {{"LAVA_CUDA_LANES", "3"},        {"LAVA_CUDA_LANES", "64"},
                                                     {"LAVA_CUDA_SHARED_STEP", "yes"}, {"LAVA_CUDA_SHARED_STEP", "2"},
                                                     {"LAVA_CUDA_PERSISTENT_MAX", "-5"}, {"LAVA_CUDA_BOUNDED_PASSES", "2"}};
  for (const auto& [name, value] : bad) {
    ScopedEnv e(name, value);
    try {
      KedadryCordonnier2024Cuda s(makeNumerics(1.0, 1.0), t);
      ADD_FAILURE() << name << "=" << value << " was accepted";
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find(name), std::string::npos) << ex.what();
    }
  }
}

TEST_P(CudaBothModels, HuppertDiscAgreesWithTheCpu) {
  // docs/physics.md C1 on a flat plane; both backends from the same state to the same times.
  REQUIRE_GPU();
  const double V = 1000.0, mu = 1000.0;
  auto t = makeTerrain(100, 100, 2.0, -100.0, -100.0, [](double, double) { return 0.0; });
  const Numerics num = makeNumerics(1.0, V / (M_PI * 144.0), GetParam(), mu);
  const ParticleSet p0 = huppertDisc(num, t, V);
  KedadryCordonnier2024Cpu cpu(num, t);
  KedadryCordonnier2024Cuda gpu(num, t);
  cpu.setParticles(p0);
  gpu.setParticles(p0);
  const double c = 2600.0 * 9.81 / (3 * mu), eta = 0.893914;
  for (double time : {1e3, 5e3}) {
    const StepStats sc = cpu.advance(time);
    const StepStats sg = gpu.advance(time);
    EXPECT_EQ(gpu.time(), time);
    const ParticleSet a = cpu.particles(), b = gpu.particles();
    const double rc = frontRadius(a, 0, 0), rg = frontRadius(b, 0, 0);
    const double expect = eta * std::pow(c * V * V * V * time, 0.125);
    EXPECT_NEAR(rg / rc, 1.0, 0.01) << "t = " << time << ": cpu " << rc << " m, gpu " << rg << " m";
    EXPECT_NEAR(rg / expect, 1.0, 0.05) << "t = " << time << ": gpu " << rg << " m, Huppert " << expect << " m";
    EXPECT_NEAR(double(sg.steps) / double(sc.steps), 1.0, 0.05) << sc.steps << " cpu steps, " << sg.steps << " gpu";
    EXPECT_NEAR(gpu.residentVolume() + gpu.outflowVolume(), V, 1e-6 * V);
    EXPECT_NEAR(gpu.residentVolume() + gpu.outflowVolume(), cpu.residentVolume() + cpu.outflowVolume(), 1e-6 * V);
    // Thickness rasters on the DEM grid: same deposit rule, so the difference is the particles' drift apart.
    std::vector<double> vc, vg;
    depositParticles(cpu.particles(), num.support, *t, t->geometry(), vc);
    depositParticles(gpu.particles(), num.support, *t, t->geometry(), vg);
    const double area = t->geometry().cellArea();
    double hmax = 0;
    for (double& v : vc) hmax = std::max(hmax, v /= area);
    for (double& v : vg) v /= area;
    EXPECT_LT(maxAbsDiff(vc, vg), 0.05 * hmax) << "t = " << time << ", peak thickness " << hmax << " m";
    double sum = 0;
    for (double v : vg) sum += v * area;
    EXPECT_NEAR(sum, gpu.residentVolume(), 1e-9 * V);
  }
}

TEST_P(CudaBothModels, UniformSheetOnAnInclineAgreesWithTheCpu) {
  // A uniform sheet on a 10% incline (docs/physics.md C3), periodic across the slope, running off the low edge.
  REQUIRE_GPU();
  const double tanb = 0.1, h0 = 1.0, a = 1.0, mu = 1000.0;
  auto t = makeTerrain(120, 40, 1.0, 0.0, 0.0, [&](double x, double) { return -tanb * x; });
  t->setPeriodic(false, true);
  const Numerics num = makeNumerics(a, h0, GetParam(), mu);
  KedadryCordonnier2024Cpu cpu(num, t);
  KedadryCordonnier2024Cuda gpu(num, t);
  fillLattice(cpu, 10, 60, 0, 40, a, h0);
  fillLattice(gpu, 10, 60, 0, 40, a, h0);
  const double V0 = cpu.residentVolume();
  EXPECT_NEAR(gpu.residentVolume(), V0, 1e-12 * V0);
  const double u_nusselt = 2600.0 * 9.81 * h0 * h0 * tanb / (3 * mu);
  // The front, at x = 60, reaches the low edge at x = 120 after about 100 m of the Nusselt speed: on the CPU it is
  // at 107 m after 60 (the sheet thins as it stretches) and 6% of the volume has left after 100.
  const double t_end = 100.0 / u_nusselt;
  for (double time : {0.5 * t_end, t_end}) {
    cpu.advance(time);
    gpu.advance(time);
    const ParticleSet pc = cpu.particles(), pg = gpu.particles();
    const Vec2 cc = centroid(pc), cg = centroid(pg);
    const double moved = cc.x - 35.0;
    EXPECT_GT(moved, 5.0);
    EXPECT_NEAR(cg.x - 35.0, moved, 0.01 * moved) << "t = " << time;
    EXPECT_NEAR(cg.y, cc.y, 0.05);
    EXPECT_NEAR(gpu.residentVolume() + gpu.outflowVolume(), V0, 1e-6 * V0);
    EXPECT_NEAR(gpu.outflowVolume(), cpu.outflowVolume(), 0.02 * V0);
    // The thickness rasters compared as a whole, not cell by cell: the lattice amplifies rounding. On the CPU
    // alone, moving the particles by 1e-9 m at the start moves a cell by 0.24 m by t_end (0.30 m for 1e-8 m),
    // at a relative L1 of 0.004 (0.014 for 1e-8 m, 0.049 for 1e-6 m); the GPU's float32 Green weights are such
    // a perturbation.
    std::vector<double> vc, vg;
    depositParticles(cpu.particles(), num.support, *t, t->geometry(), vc);
    depositParticles(gpu.particles(), num.support, *t, t->geometry(), vg);
    EXPECT_LT(relativeL1(vc, vg), 0.05) << "t = " << time << ", largest cell difference " << maxAbsDiff(vc, vg)
                                        << " m";  // cell area 1 m2: volume = thickness
  }
  EXPECT_GT(cpu.outflowVolume(), 0.01 * V0) << "the sheet must reach the low edge";
  EXPECT_GT(gpu.outflowVolume(), 0.01 * V0) << "the sheet must reach the low edge";
}

TEST(CudaSolver, VolumeConservedWithOutflowAtEdgesAndNodata) {
  // test_volume_budget.cpp through the driver with the CUDA backend: erupted = resident + outflow.
  REQUIRE_GPU();
  const OutflowWorld w = outflowWorld(Backend::Cuda);
  const Scene& scene = w.scene;
  ForecastDriver d(w.terrain, scene);
  ASSERT_STREQ(d.solver().name(), "cuda");
  for (double time = 100; time <= scene.duration; time += 100) {
    d.run(time);
    ASSERT_LT(d.budget().relativeError(), 1e-9) << "t = " << time;
  }
  expectOutflowWorldEnd(d, w);
}

TEST(CudaSolver, ClearanceMatchesTheCpu) {
  REQUIRE_GPU();
  auto t = makeTerrain(40, 40, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  const Numerics num = makeNumerics(1.0, 1.0);
  KedadryCordonnier2024Cpu cpu(num, t);
  KedadryCordonnier2024Cuda gpu(num, t);
  fillLattice(cpu, 10, 20, 10, 20, 1.0, 1.0);
  fillLattice(gpu, 10, 20, 10, 20, 1.0, 1.0);
  const std::vector<Vec2> q = {{0, 0}, {15, 15}, {22.3, 14.1}, {30, 30}};
  EXPECT_EQ(cpu.clearance(q, 5.0), gpu.clearance(q, 5.0));
}

TEST(CudaSolver, ViscosityChangedMidRunAgreesWithTheCpu) {
  // setLava reaches the device (and the captured graph): the incline sheet at 1e3 Pa s, then at 1e5 Pa s, on
  // both backends; the second half moves the sheet 100 times less far.
  REQUIRE_GPU();
  const double tanb = 0.1, h0 = 1.0, a = 1.0;
  auto t = makeTerrain(120, 40, 1.0, 0.0, 0.0, [&](double x, double) { return -tanb * x; });
  t->setPeriodic(false, true);
  const Numerics num = makeNumerics(a, h0, VelocityModel::Green, 1000.0);
  KedadryCordonnier2024Cpu cpu(num, t);
  KedadryCordonnier2024Cuda gpu(num, t);
  fillLattice(cpu, 10, 40, 0, 40, a, h0);
  fillLattice(gpu, 10, 40, 0, 40, a, h0);
  const double t_half = 20.0 / (2600.0 * 9.81 * h0 * h0 * tanb / 3000.0);  // ~20 m at 1e3 Pa s
  cpu.advance(t_half);
  gpu.advance(t_half);
  const double x_half = centroid(cpu.particles()).x;
  LavaProperties stiff = num.lava;
  stiff.viscosity = 1e5;
  cpu.setLava(stiff);
  gpu.setLava(stiff);
  EXPECT_DOUBLE_EQ(gpu.numerics().lava.viscosity, 1e5);
  cpu.advance(2 * t_half);
  gpu.advance(2 * t_half);
  const double dc = centroid(cpu.particles()).x - x_half, dg = centroid(gpu.particles()).x - x_half;
  EXPECT_GT(dc, 0.0);
  EXPECT_LT(dc, 0.05 * (x_half - 25.0)) << "the stiffer lava must move about 100 times less far";
  EXPECT_NEAR(dg, dc, 0.02 * (x_half - 25.0)) << "cpu moved " << dc << " m, gpu " << dg << " m";
  EXPECT_THROW(gpu.setStepObserver([](const StepView&) {}), std::logic_error);
}
