// The cells of one row of a neighbour loop as runs of cells stored one after another, for both backends'
// neighbour grids: with cells in row-major order and their particles in cell order, a run is one range of
// consecutive particles, visited in the order a loop over the cells one by one would visit them.
#pragma once

#include "lava_forecast/core/types.hpp"

namespace lava {

/// Stored cells first..last of a row (empty when first > last), whose index in the loop's unwrapped window is
/// the stored one plus `shift` (so that the image of a neighbour in it is known without a minimum-image search).
struct CellRun {
  int first, last, shift;
};

/// Run k (0 or 1) of the window's cells ilo..ihi (ilo <= ihi, unwrapped) on an axis of n cells. A bounded axis
/// gives one run clamped to the grid; a periodic one gives two where the window wraps (it spans at most one
/// period) and one where it lies within the axis or spans all of it (shift 0: the minimum image is the
/// caller's). One function of k, so that a loop `for k in 0, 1` compiles its body once.
LAVA_HD CellRun rowRun(int k, int ilo, int ihi, int n, bool periodic) {
  if (!periodic) return k ? CellRun{0, -1, 0} : CellRun{ilo > 0 ? ilo : 0, ihi < n - 1 ? ihi : n - 1, 0};
  if (ilo < 0) return k ? CellRun{0, ihi, 0} : CellRun{ilo + n, n - 1, -n};
  if (ihi >= n) return k ? CellRun{0, ihi - n, n} : CellRun{ilo, n - 1, 0};
  return k ? CellRun{0, -1, 0} : CellRun{ilo, ihi, 0};
}

}  // namespace lava
