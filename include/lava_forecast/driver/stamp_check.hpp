// When an input stamped by its sender takes effect on the nowcast's clock (ROS time in the node). ROS-free.
//
// A bag played without --clock hands a node on wall time stamps from when it was recorded: taken at face value,
// the first observation would start the eruption months ago and the nowcast would simulate the whole gap before
// its first forecast. Such stamps are clamped to the clock, with a warning; stamps from the future are refused.
#pragma once

#include <limits>
#include <string>

namespace lava {

/// How far an input's stamp may lie from the clock [s].
struct StampLimits {
  double max_future = 5.0;   ///< later than now + this: refused
  double max_past = 3600.0;  ///< earlier than now - this: taken as now; <= 0: no limit
};

/// When an input takes effect.
struct StampedTime {
  double time = 0.0;     ///< [s]
  bool clamped = false;  ///< the stamp was older than StampLimits::max_past: `time` is now
  std::string warning;   ///< when clamped: what happened and why, for the log
};

/// The time an input stamped `stamp` [s] takes effect, on a clock that reads `now` [s]: a zero stamp is now, a stamp
/// more than max_past before now is now (clamped, with a warning), any other stamp is itself. Throws InputError when
/// the stamp is more than max_future after now, or not finite.
StampedTime stampedTime(double stamp, double now, const StampLimits& limits);

/// Notices the clock going backwards (a bag played again, a simulator reset). The nowcast never runs backwards:
/// inputs stamped after such a jump take effect at the nowcast's time, so the warning says so once per jump.
class ClockWatch {
 public:
  /// Jumps back by at most `tolerance` [s] pass silently (clocks of separate publishers jitter).
  explicit ClockWatch(double tolerance = 1.0) : tolerance_(tolerance) {}
  /// The warning for a clock that reads `now` [s] more than the tolerance before the latest reading, else empty.
  std::string observe(double now);

 private:
  double tolerance_;
  double latest_ = -std::numeric_limits<double>::infinity();
};

}  // namespace lava
