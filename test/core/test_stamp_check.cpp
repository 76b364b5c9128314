// When inputs take effect (driver/stamp_check.hpp): a stamp far in the past is clamped to the clock with a
// warning, never simulated as a gap; a stamp in the future is refused; the clock going back is noticed once.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/driver/nowcaster.hpp"
#include "lava_forecast/driver/stamp_check.hpp"
#include "test_worlds.hpp"

using namespace lava;

namespace {
constexpr double kNow = 1797514566.0;  // 2026-12-17, a wall clock's ROS time
}

TEST(StampCheck, RecentStampsAreThemselvesAndZeroIsNow) {
  const StampLimits lim;  // 5 s ahead, 1 h back
  EXPECT_EQ(stampedTime(kNow - 40, kNow, lim).time, kNow - 40);
  EXPECT_FALSE(stampedTime(kNow - 40, kNow, lim).clamped);
  EXPECT_EQ(stampedTime(kNow - 3600, kNow, lim).time, kNow - 3600);  // the limit itself is kept
  EXPECT_EQ(stampedTime(kNow + 5, kNow, lim).time, kNow + 5);
  EXPECT_EQ(stampedTime(0.0, kNow, lim).time, kNow);
  EXPECT_TRUE(stampedTime(kNow, kNow, lim).warning.empty());
}

TEST(StampCheck, AStampMonthsOldIsClampedToNowWithAWarning) {
  const double recorded = kNow - 120 * 86400.0;  // a bag recorded four months ago, played without --clock
  const StampedTime t = stampedTime(recorded, kNow, StampLimits{});
  EXPECT_EQ(t.time, kNow);
  EXPECT_TRUE(t.clamped);
  EXPECT_NE(t.warning.find("120.00 days before the clock"), std::string::npos) << t.warning;
  EXPECT_NE(t.warning.find("--clock"), std::string::npos) << t.warning;
  EXPECT_NE(t.warning.find("~max_past_stamp"), std::string::npos) << t.warning;
  // Just past the limit is clamped too; no limit keeps any stamp.
  EXPECT_TRUE(stampedTime(kNow - 3601, kNow, StampLimits{}).clamped);
  EXPECT_EQ(stampedTime(recorded, kNow, StampLimits{5.0, 0.0}).time, recorded);
}

TEST(StampCheck, FutureAndNonFiniteStampsAreRefused) {
  try {
    stampedTime(kNow + 6, kNow, StampLimits{});
    FAIL() << "a stamp 6 s ahead passed a 5 s limit";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("in the future"), std::string::npos) << e.what();
  }
  EXPECT_THROW(stampedTime(NAN, kNow, StampLimits{}), InputError);
  EXPECT_THROW(stampedTime(INFINITY, kNow, StampLimits{}), InputError);
}

TEST(StampCheck, TheClockGoingBackIsNoticedOncePerJump) {
  ClockWatch w(1.0);
  EXPECT_TRUE(w.observe(1000).empty());
  EXPECT_TRUE(w.observe(1010).empty());
  EXPECT_TRUE(w.observe(1009.5).empty()) << "jitter within the tolerance";
  const std::string warning = w.observe(200);
  EXPECT_NE(warning.find("went back"), std::string::npos) << warning;
  EXPECT_NE(warning.find("nowcast's time"), std::string::npos) << warning;
  EXPECT_TRUE(w.observe(201).empty()) << "the same jump warned twice";
}

/// The rule where it matters: a vent first observed with a months-old stamp, clamped, erupts from now, so the
/// nowcast holds no lava yet and the forecast's erupted volume is rate x horizon, not rate x (gap + horizon).
TEST(StampCheck, AClampedFirstObservationStartsTheEruptionNow) {
  auto terrain = testing_worlds::makeTerrain(40, 20, 5.0, 0.0, 0.0, [](double x, double) { return 0.2 * x; });
  Scene s;
  s.duration = 30.0;
  s.solver.backend = Backend::Cpu;
  s.solver.threads = 1;
  s.solver.particle_spacing = 5.0;
  NowcastInputs inputs(terrain, s);
  Nowcaster nowcaster(terrain, s);
  // A 5 min old stamp against a 1 min limit: short enough that a broken rule fails fast instead of simulating months.
  const double now = 1.0e6, recorded = now - 300.0;
  VentObservation o;
  o.time = stampedTime(recorded, now, StampLimits{5.0, 60.0}).time;
  o.vent.id = "v1";
  o.vent.position = {150.0, 50.0};
  o.vent.rate = RateSchedule::constant(2.0);
  NowcastEvent e;
  ASSERT_EQ(inputs.observe(o, &e), VentChange::Started);
  nowcaster.apply(e);
  nowcaster.catchUp(now);
  EXPECT_EQ(nowcaster.time(), now);
  const NowcastForecast f = nowcaster.forecast();
  EXPECT_NEAR(f.summary.budget.erupted, 2.0 * 30.0, 1e-9);
  EXPECT_EQ(f.start, now);
}
