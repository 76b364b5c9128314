#include "lava_forecast/driver/stamp_check.hpp"

#include <cmath>
#include <sstream>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {
namespace {

/// "3.2 days", "5.1 h", "12 min", "40 s": how far apart two times are, for a person.
std::string gap(double s) {
  std::ostringstream o;
  o.precision(2);
  if (s >= 2 * 86400) o << std::fixed << s / 86400 << " days";
  else if (s >= 2 * 3600) o << std::fixed << s / 3600 << " h";
  else if (s >= 120) o << std::fixed << s / 60 << " min";
  else o << std::fixed << s << " s";
  return o.str();
}

}  // namespace

StampedTime stampedTime(double stamp, double now, const StampLimits& limits) {
  StampedTime out;
  if (!std::isfinite(stamp)) throw InputError("stamp " + numberText(stamp, 15) + " is not a time");
  if (stamp == 0.0) {
    out.time = now;
    return out;
  }
  if (stamp > now + limits.max_future)
    throw InputError("stamp " + numberText(stamp, 15) + " is " + numberText(stamp - now, 15) +
                     " s in the future (limit ~max_future_stamp = " + numberText(limits.max_future, 15) + " s)");
  if (limits.max_past > 0 && stamp < now - limits.max_past) {
    out.time = now;
    out.clamped = true;
    out.warning = "stamp " + numberText(stamp, 15) + " is " + gap(now - stamp) + " before the clock (" +
                  numberText(now, 15) + "; limit ~max_past_stamp = " + numberText(limits.max_past, 15) +
                  " s): taken as now, not simulated as a gap (a bag played without --clock?)";
    return out;
  }
  out.time = stamp;
  return out;
}

std::string ClockWatch::observe(double now) {
  std::string warning;
  if (now < latest_ - tolerance_)
    warning = "the clock went back " + gap(latest_ - now) + " (from " + numberText(latest_, 15) + " to " +
              numberText(now, 15) +
              "; a bag played again or a simulator reset?): inputs take effect at the nowcast's time, which never "
              "runs backwards; ~reset restarts the nowcast at the clock's time";
  latest_ = now;
  return warning;
}

}  // namespace lava
