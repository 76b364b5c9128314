// No silent loss: erupted = resident + outflow at every output, with lava leaving the map.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/driver/forecast_driver.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

TEST(VolumeBudget, ConservedToRoundOffWithOutflowAtEdgesAndNodata) {
  // A 20% incline running off the low (west) edge, with a nodata hole in the flow path.
  const OutflowWorld w = outflowWorld(Backend::Cpu);
  const Scene& scene = w.scene;
  ForecastDriver d(w.terrain, scene);
  for (double time = 100; time <= scene.duration; time += 100) {
    d.run(time);
    ASSERT_LT(d.budget().relativeError(), 1e-9) << "t = " << time;
  }
  expectOutflowWorldEnd(d, w);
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
