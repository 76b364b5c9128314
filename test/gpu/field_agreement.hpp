// One evaluation of the fields on both backends, compared particle by particle.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../core/test_worlds.hpp"

namespace lava {
namespace testing_worlds {

/// The CPU's and the GPU's fields of the same particles, matched by position: equal positions, thickness to
/// 1e-10 m (fixed point on both sides), supports to 1e-9 m, velocities to `utol` of the fastest (the GPU's
/// Green weights are float32).
inline void expectSameFields(const ParticleSet& pc, const ParticleSet& pg, double utol) {
  ASSERT_EQ(pc.size(), pg.size());
  const auto ic = byPosition(pc), ig = byPosition(pg);
  double umax = 0;
  for (std::size_t i = 0; i < pc.size(); ++i) umax = std::max(umax, std::hypot(pc.ux[i], pc.uy[i]));
  ASSERT_GT(umax, 0);
  for (std::size_t k = 0; k < ic.size(); ++k) {
    const std::size_t a = ic[k], b = ig[k];
    ASSERT_EQ(pc.x[a], pg.x[b]);
    ASSERT_NEAR(pc.h[a], pg.h[b], 1e-10) << "particle at " << pc.x[a] << ", " << pc.y[a];
    ASSERT_NEAR(pc.support[a], pg.support[b], 1e-9);
    ASSERT_NEAR(pc.ux[a], pg.ux[b], utol * umax) << "particle at " << pc.x[a] << ", " << pc.y[a];
    ASSERT_NEAR(pc.uy[a], pg.uy[b], utol * umax) << "particle at " << pc.x[a] << ", " << pc.y[a];
  }
}

}  // namespace testing_worlds
}  // namespace lava
