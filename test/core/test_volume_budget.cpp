// No silent loss: erupted = resident + outflow at every output, with lava leaving the map.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/core/forecast_driver.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

TEST(VolumeBudget, ConservedToRoundOffWithOutflowAtEdgesAndNodata) {
  // A 20% incline running off the low (west) edge, with a nodata hole in the flow path.
  const OutflowWorld w = outflowWorld(Backend::Cpu);
  const auto& t = w.terrain;
  const Scene& scene = w.scene;
  const RateSchedule& sched = w.schedule;
  ForecastDriver d(t, scene);
  double worst = 0;
  for (double time = 100; time <= scene.duration; time += 100) {
    d.run(time);
    const VolumeBudget b = d.budget();
    worst = std::max(worst, b.relativeError());
    ASSERT_LT(b.relativeError(), 1e-9) << "t = " << time;
  }
  const VolumeBudget b = d.budget();
  EXPECT_NEAR(b.erupted, sched.volume(0, 2500), 1e-9 * b.erupted);
  EXPECT_GT(b.outflow, 0.1 * b.erupted) << "the test must actually lose lava over the edge";
  // The splat holds exactly the resident volume.
  const Grid<float> th = d.thicknessNow();
  double sum = 0;
  for (float h : th.data) if (!std::isnan(h)) sum += h;
  EXPECT_NEAR(sum * t->geometry().cellArea(), b.resident, 1e-6 * b.resident);
}

TEST(VolumeBudget, ScheduleIntegralIsExact) {
  RateSchedule s;
  s.points = {{10.0, 0.0}, {20.0, 10.0}};
  s.end = 40.0;
  EXPECT_DOUBLE_EQ(s.volume(0, 20), 50.0);
  EXPECT_DOUBLE_EQ(s.volume(0, 100), 50.0 + 200.0);
  EXPECT_DOUBLE_EQ(s.rate(5.0), 0.0);
  EXPECT_DOUBLE_EQ(s.rate(15.0), 5.0);
  EXPECT_DOUBLE_EQ(s.rate(45.0), 0.0);
}
