// The thickness outputs' splat over a window of cells (core/deposit.hpp): the same volumes as over the whole
// DEM, to the bit, at a cost of the flow's cells; and the driver's samples, which use it.
#include <gtest/gtest.h>

#include <cstring>

#include "lava_forecast/core/deposit.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Ten minutes of the default scene on the CPU: particles with thicknesses, supports and a flow front.
const ForecastDriver& crater() {
  static const ForecastDriver* d = [] {
    auto* f = new ForecastDriver(bundledDem(), craterScene(Backend::Cpu, 600.0));
    f->run(600.0);
    return f;
  }();
  return *d;
}

}  // namespace

TEST(Deposit, AWindowHoldsTheWholeRastersVolumesToTheBit) {
  const ForecastDriver& d = crater();
  ParticleSet p = d.particles();
  ASSERT_GT(p.size(), 50u);
  const RasterGeometry& geo = d.terrain().geometry();
  // A particle off the raster's east edge, one with its kernel over the edge, and one with no support yet.
  p.push(geo.x_min + geo.cols * geo.dx + 500.0, geo.cellCentreY(10), 100.0);
  p.push(geo.x_min + 5.0, geo.cellCentreY(20), 100.0);
  p.support.back() = 3 * geo.dx;
  const double support = d.solver().numerics().support;
  std::vector<double> whole, part;
  depositParticles(p, support, d.terrain(), geo, whole);
  const CellWindow w = depositWindow(p, support, geo);
  depositParticles(p, support, d.terrain(), geo, w, part);
  ASSERT_EQ(part.size(), w.size());
  EXPECT_LT(w.size(), geo.size() / 2) << "the window spans the flow, not the DEM";
  std::size_t outside = 0, differ = 0;
  for (int r = 0; r < geo.rows; ++r)
    for (int c = 0; c < geo.cols; ++c) {
      const double v = whole[static_cast<std::size_t>(r) * geo.cols + c];
      if (!w.contains(r, c)) outside += v != 0.0;
      else differ += !sameBits(v, part[w.at(r, c)]);
    }
  EXPECT_EQ(outside, 0u) << "cells with lava outside the window";
  EXPECT_EQ(differ, 0u) << "window cells that differ from the whole raster's";
}

TEST(Deposit, NoParticlesOnTheRasterGiveAnEmptyWindow) {
  const RasterGeometry geo = bundledDem()->geometry();
  ParticleSet p;
  EXPECT_EQ(depositWindow(p, 30.0, geo).size(), 0u);
  p.push(geo.x_min - 1000.0, geo.y_max + 1000.0, 10.0);
  EXPECT_EQ(depositWindow(p, 30.0, geo).size(), 0u);
  const CellWindow one = CellWindow().with(3, 4);
  EXPECT_EQ(one.size(), 1u);
  EXPECT_TRUE(one.contains(3, 4));
  const CellWindow two = one.with(1, 7);
  EXPECT_EQ(two.row0, 1);
  EXPECT_EQ(two.col0, 4);
  EXPECT_EQ(two.rows, 3);
  EXPECT_EQ(two.cols, 4);
}

TEST(Deposit, TheDriversThicknessIsTheWholeRastersSplat) {
  // thicknessNow splats over the flow's window; here the solver's particles over the whole DEM.
  const ForecastDriver& d = crater();
  const Grid<float> h = d.thicknessNow();
  std::vector<double> vol;
  depositParticles(d.solver().particles(), d.solver().numerics().support, d.terrain(), d.terrain().geometry(), vol);
  const RasterGeometry& geo = d.terrain().geometry();
  ASSERT_EQ(h.data.size(), vol.size());
  std::size_t differ = 0, wet = 0;
  for (std::size_t i = 0; i < vol.size(); ++i) {
    const float want = std::isnan(d.terrain().elevation().data[i]) ? NAN : static_cast<float>(vol[i] * (1.0 / geo.cellArea()));
    differ += !(std::isnan(want) && std::isnan(h.data[i])) && want != h.data[i];
    wet += h.data[i] > 0;
  }
  EXPECT_GT(wet, 10u);
  EXPECT_LE(differ, 1u) << "only the vent's cell may differ: it also shows the lava the vent still holds";
}
