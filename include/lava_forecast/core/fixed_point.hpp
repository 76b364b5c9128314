// Order-independent accumulation of thickness sums.
//
// Each term is rounded to a fixed quantum (2^-40 m, about 1e-12 m) and summed as a 64-bit integer. Integer
// addition is associative, so a particle's thickness does not depend on the order its neighbours are visited
// in: thread count, cell layout and the GPU's sort order give bit-identical thickness, and identical
// neighbourhoods give identical thickness. The latter makes the lake at rest exact: on a flat surface
// S_j - S_i is exactly zero and so is the velocity (docs/method.md, "Well-balancing").
#pragma once

#include <cmath>
#include <cstdint>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace fixedpoint {

constexpr double kScale = 1099511627776.0;  // 2^40 [1/m]; the range is +-8.4e6 m

LAVA_HD std::int64_t toFixed(double v) { return static_cast<std::int64_t>(llrint(v * kScale)); }
LAVA_HD double toDouble(std::int64_t a) { return static_cast<double>(a) * (1.0 / kScale); }

}  // namespace fixedpoint
}  // namespace lava
