#include "lava_forecast/formats/utc_time.hpp"

#include <cmath>
#include <cstdio>
#include <cstdint>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace {

struct CivilTime {
  long long year;
  int month, day, hour, minute, second;
};

// Days from civil and back (H. Hinnant's algorithms): proleptic Gregorian, no time zone, no leap seconds, and
// no dependence on the process's TZ or locale, which gmtime_r/timegm would bring.
long long daysFromCivil(long long y, int m, int d) {
  y -= m <= 2;
  const long long era = (y >= 0 ? y : y - 399) / 400;
  const long long yoe = y - era * 400;
  const long long doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const long long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

CivilTime civil(double unix_s) {
  const long long t = static_cast<long long>(std::floor(unix_s));
  long long days = t / 86400, secs = t % 86400;
  if (secs < 0) secs += 86400, --days;
  const long long z = days + 719468;
  const long long era = (z >= 0 ? z : z - 146096) / 146097;
  const long long doe = z - era * 146097;
  const long long yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const long long doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const long long mp = (5 * doy + 2) / 153;
  CivilTime c;
  c.day = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  c.month = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  c.year = yoe + era * 400 + (c.month <= 2);
  c.hour = static_cast<int>(secs / 3600);
  c.minute = static_cast<int>(secs / 60 % 60);
  c.second = static_cast<int>(secs % 60);
  return c;
}

std::string format(double unix_s, const char* fmt) {
  if (!std::isfinite(unix_s)) return "unknown time";
  const CivilTime c = civil(unix_s);
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, c.year, c.month, c.day, c.hour, c.minute, c.second);
  return buf;
}

}  // namespace

std::string isoUtc(double unix_s) { return format(unix_s, "%04lld-%02d-%02dT%02d:%02d:%02dZ"); }
std::string folderUtc(double unix_s) { return format(unix_s, "%04lld-%02d-%02dT%02d-%02d-%02dZ"); }

std::string displayUtc(double unix_s) {
  if (std::isfinite(unix_s) && civil(unix_s).second == 0) return format(unix_s, "%04lld-%02d-%02d %02d:%02d UTC");
  return format(unix_s, "%04lld-%02d-%02d %02d:%02d:%02d UTC");
}

std::string spanText(double seconds) {
  char buf[64];
  const long long s = std::llround(std::abs(seconds));
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%lld s", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%lld min", (s + 30) / 60);
  } else if (s < 2 * 86400) {
    const long long m = (s + 30) / 60;
    if (m % 60 == 0) std::snprintf(buf, sizeof buf, "%lld h", m / 60);
    else std::snprintf(buf, sizeof buf, "%lld h %lld min", m / 60, m % 60);
  } else {
    const long long h = (s + 1800) / 3600;
    if (h % 24 == 0) std::snprintf(buf, sizeof buf, "%lld d", h / 24);
    else std::snprintf(buf, sizeof buf, "%lld d %lld h", h / 24, h % 24);
  }
  return seconds < 0 ? "-" + std::string(buf) : std::string(buf);
}

std::string forecastTimeText(double start_unix_s, double horizon) {
  return displayUtc(start_unix_s) + " + " + spanText(horizon);
}

double parseIsoUtc(const std::string& text) {
  long long y = 0;
  int mo = 0, d = 0, h = 0, mi = 0, s = 0, n = 0;
  char sep = 0;
  const char* p = text.c_str();
  bool ok = std::sscanf(p, "%4lld-%2d-%2d%c%2d:%2d%n", &y, &mo, &d, &sep, &h, &mi, &n) == 6 && (sep == 'T' || sep == ' ');
  if (ok) {
    p += n;
    if (*p == ':') {
      int m2 = 0;
      ok = std::sscanf(p, ":%2d%n", &s, &m2) == 1;
      p += m2;
    }
    const std::string zone(p);
    ok = ok && (zone == "Z" || zone == "+00:00" || zone == " UTC");
  }
  ok = ok && mo >= 1 && mo <= 12 && d >= 1 && d <= 31 && h <= 23 && mi <= 59 && s <= 59 && h >= 0 && mi >= 0 && s >= 0;
  if (ok) {
    static const int kDays[] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    ok = d <= kDays[mo - 1] && !(mo == 2 && d == 29 && !leap);
  }
  if (!ok)
    throw InputError("'" + text + "' is not a UTC time like 2026-12-17T14:05:00Z");
  return static_cast<double>(daysFromCivil(y, mo, d) * 86400 + h * 3600 + mi * 60 + s);
}

}  // namespace lava
