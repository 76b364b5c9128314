// Numbers in error and log messages: ten significant digits by default, enough to tell map coordinates apart to
// the millimetre and short for small values; 15 for Unix times and GDAL metadata; 17 where text must read back as
// the same double (parameters echoed as YAML).
#pragma once

#include <sstream>
#include <string>

namespace lava {

inline std::string numberText(double v, int significant_digits = 10) {
  std::ostringstream s;
  s.precision(significant_digits);
  s << v;
  return s.str();
}

}  // namespace lava
