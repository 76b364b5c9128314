// Times of forecasts as people and file systems read them. A forecast's start is a count of seconds since
// 1970-01-01T00:00:00Z (Unix time, leap seconds not counted): ROS time on a wall clock or in a bag, and the CLI's
// --start. Every product states it in UTC.
#pragma once

#include <string>

namespace lava {

/// "2026-12-17T14:05:00Z" (ISO 8601, whole seconds, rounded down) of `unix_s` [s since the Unix epoch].
std::string isoUtc(double unix_s);

/// "2026-12-17T14-05-00Z": isoUtc with the colons, which Windows and some archives refuse in file names, as '-'.
std::string folderUtc(double unix_s);

/// "2026-12-17 14:05 UTC" (seconds shown only when not zero: "2026-12-17 14:05:30 UTC").
std::string displayUtc(double unix_s);

/// A span for titles: "45 s", "30 min", "6 h", "1 h 30 min", "2 d 3 h" (rounded to the unit shown) [s].
std::string spanText(double seconds);

/// A map title's time: "2026-12-17 14:05 UTC + 30 min" for a forecast from `start_unix_s` over `horizon` [s].
std::string forecastTimeText(double start_unix_s, double horizon);

/// Parses "2026-12-17T14:05:00Z" (also with a space for the T, without seconds, or with "+00:00" for the Z) into
/// Unix time [s]. Throws InputError naming the text when it is not such a UTC time.
double parseIsoUtc(const std::string& text);

}  // namespace lava
