// backend: auto (backends/solver_factory.hpp): the cheaper backend for the forecast's particle count.
#include <gtest/gtest.h>

#include <string>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "test_worlds.hpp"

using namespace lava;

TEST(BackendChoice, FewParticlesStayOnTheCpuManyGoToTheGpu) {
  // With the measured costs a step's GPU floor outweighs the CPU's work for a handful of particles on two
  // cores; from the crossover count on, the GPU is cheaper, and more so with fewer cores.
  const BackendCosts c;
  const double crossover = c.gpu_step_floor / (c.cpuStep(1, 2) - c.gpu_particle_step);
  EXPECT_EQ(chooseBackend({0.5 * crossover}, 2, true), Backend::Cpu);
  EXPECT_EQ(chooseBackend({2.0 * crossover}, 2, true), Backend::Cuda);
  EXPECT_EQ(chooseBackend({2.0 * crossover}, 16, true), Backend::Cpu) << "16 cores move the crossover up";
  EXPECT_EQ(chooseBackend({1e6}, 16, true), Backend::Cuda);
}

TEST(BackendChoice, PicksTheFasterOfTheMeasuredH200HostsBackends) {
  // lava_bench on an H200 and its host's 16 cores in one run (docs/benchmarks/gpu.md, 2026-12-24): 100 particles
  // 0.283 ms a step on the GPU, 0.233 ms on the CPU; 1000 particles 0.187 ms, 0.436 ms; 1e4 0.320 ms, 4.06 ms.
  EXPECT_EQ(chooseBackend({100}, 16, true), Backend::Cpu);
  EXPECT_EQ(chooseBackend({1000}, 16, true), Backend::Cuda);
  EXPECT_EQ(chooseBackend({1e4}, 16, true), Backend::Cuda);
}

TEST(BackendChoice, NoUsableGpuMeansTheCpuAndSaysSo) {
  std::string why;
  EXPECT_EQ(chooseBackend({1e6}, 2, false, &why), Backend::Cpu);
  EXPECT_NE(why.find("no usable GPU"), std::string::npos) << why;
  EXPECT_NE(why.find("1000000 particles"), std::string::npos) << why;
}

TEST(BackendChoice, TheDriverAsksForTheWholeEruption) {
  // The driver's workload is the forecast's erupted volume in particles, and auto's log line names the choice.
  const Scene s = testing_worlds::craterScene(Backend::Auto, 600.0);
  std::string log;
  const ForecastDriver d(testing_worlds::bundledDem(), s, &log);
  EXPECT_EQ(log.rfind("backend: ", 0), 0u) << log;
  if (!cudaAvailable()) EXPECT_STREQ(d.solver().name(), "cpu");
  const double particles = 50.0 * 600.0 / d.summary().numerics.particle_volume;
  EXPECT_NE(log.find(std::to_string(static_cast<long>(particles + 0.5)) + " particles"), std::string::npos) << log;
}

TEST(BackendChoice, EnsemblesRunAFewBatchesOnEachGpu) {
  EXPECT_EQ(batchesPerGpu(1000, 1, 0), kMaxBatchesPerGpu);
  EXPECT_EQ(batchesPerGpu(200, 1, 0), 4);
  EXPECT_EQ(batchesPerGpu(100, 1, 0), 2);
  EXPECT_EQ(batchesPerGpu(40, 1, 0), 1) << "too few to share out";
  EXPECT_EQ(batchesPerGpu(100, 4, 0), 1) << "25 members a GPU";
  EXPECT_EQ(batchesPerGpu(10, 1, 3), 3) << "ensemble.batches_per_gpu wins";
}
