// Numbers in error and log messages: ten significant digits, enough to tell map coordinates apart to the
// millimetre and short for small values.
#pragma once

#include <sstream>
#include <string>

namespace lava {

inline std::string numberText(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace lava
