#include "lava_forecast/core/grid_map_layout.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "lava_forecast/core/number_text.hpp"

namespace lava {

namespace {

/// round(length / resolution) cells, as grid_map's setGeometry makes them.
int cellsAlong(double length, double resolution, const char* axis) {
  if (!std::isfinite(length) || !(length > 0))
    throw InputError(std::string("the grid map's length_") + axis + " must be a positive number of metres (got " +
                     numberText(length) + ")");
  const double n = std::round(length / resolution);
  if (!(n >= 1) || n > 1e6)
    throw InputError(std::string("the grid map's length_") + axis + " of " + numberText(length) + " m holds " + numberText(n) +
                     " cells of " + numberText(resolution) + " m: 1 to 1e6 are taken");
  return static_cast<int>(n);
}
}  // namespace

Grid<double> gridFromGridMap(const GridMapFields& m, const std::string& layer, double shift_x, double shift_y,
                             double shift_z) {
  if (!std::isfinite(m.resolution) || !(m.resolution > 0))
    throw InputError("the grid map's resolution must be a positive number of metres per cell (got " +
                     numberText(m.resolution) + ")");
  const int nx = cellsAlong(m.length_x, m.resolution, "x"), ny = cellsAlong(m.length_y, m.resolution, "y");
  if (!std::isfinite(m.position_x) || !std::isfinite(m.position_y))
    throw InputError("the grid map's position is not finite");
  const double* q = m.orientation;
  const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (qn > 0 && (std::abs(q[0]) + std::abs(q[1]) + std::abs(q[2])) / qn > 1e-9)
    throw InputError("the grid map's pose is rotated: grid_map lays its cells along its frame's axes, so only the "
                     "identity orientation is taken");
  if (m.data.size() < m.layers.size())
    throw InputError("the grid map names " + std::to_string(m.layers.size()) + " layers but holds " +
                     std::to_string(m.data.size()) + " data arrays");
  const auto it = std::find(m.layers.begin(), m.layers.end(), layer);
  if (it == m.layers.end()) {
    std::string have;
    for (const std::string& l : m.layers) have += (have.empty() ? "'" : ", '") + l + "'";
    throw InputError("the grid map has no layer '" + layer + "' (its layers: " + (have.empty() ? "none" : have) +
                     "; ~terrain/grid_map_layer names the one to take)");
  }
  const GridMapLayerData& d = m.data[static_cast<std::size_t>(it - m.layers.begin())];

  // grid_map's layout: dim[0] is the outer (slow) index. Column-major (Eigen's default): "column_index" outer, of
  // size cols = ny, then "row_index" of size rows = nx. Row-major: the other way round.
  if (d.dims.size() != 2)
    throw InputError("layer '" + layer + "' has a layout of " + std::to_string(d.dims.size()) +
                     " dimensions: a grid map layer has 2 (column_index, row_index)");
  bool column_major;
  if (d.dims[0].label == "column_index" && d.dims[1].label == "row_index") column_major = true;
  else if (d.dims[0].label == "row_index" && d.dims[1].label == "column_index") column_major = false;
  else
    throw InputError("layer '" + layer + "' has layout labels '" + d.dims[0].label + "', '" + d.dims[1].label +
                     "': grid_map writes 'column_index', 'row_index' (or 'row_index', 'column_index')");
  const std::uint32_t rows = column_major ? d.dims[1].size : d.dims[0].size;
  const std::uint32_t cols = column_major ? d.dims[0].size : d.dims[1].size;
  if (static_cast<int>(rows) != nx || static_cast<int>(cols) != ny)
    throw InputError("layer '" + layer + "' is " + std::to_string(rows) + " x " + std::to_string(cols) +
                     " cells, the map's lengths and resolution make " + std::to_string(nx) + " x " +
                     std::to_string(ny));
  const std::size_t need = static_cast<std::size_t>(d.data_offset) + static_cast<std::size_t>(nx) * ny;
  if (d.data.size() < need)
    throw InputError("layer '" + layer + "' holds " + std::to_string(d.data.size()) + " values, its layout needs " +
                     std::to_string(need));
  if (m.outer_start_index >= nx || m.inner_start_index >= ny)
    throw InputError("the grid map's start index (" + std::to_string(m.outer_start_index) + ", " +
                     std::to_string(m.inner_start_index) + ") lies outside its " + std::to_string(nx) + " x " +
                     std::to_string(ny) + " cells");

  RasterGeometry g;
  g.cols = nx;
  g.rows = ny;
  g.dx = g.dy = m.resolution;
  g.x_min = m.position_x - 0.5 * nx * m.resolution + shift_x;
  g.y_max = m.position_y + 0.5 * ny * m.resolution + shift_y;
  Grid<double> out(g);
  std::size_t finite = 0;
  for (int r = 0; r < ny; ++r) {
    const int j = r;  // grid_map's second index runs south from the map's northern edge
    const std::size_t bj = static_cast<std::size_t>((j + m.inner_start_index) % ny);
    for (int c = 0; c < nx; ++c) {
      const int i = nx - 1 - c;  // its first index runs west from the eastern edge
      const std::size_t bi = static_cast<std::size_t>((i + m.outer_start_index) % nx);
      const float v = d.data[d.data_offset + (column_major ? bj * nx + bi : bi * ny + bj)];
      if (std::isinf(v))
        throw InputError("layer '" + layer + "' holds an infinite value (buffer index " + std::to_string(bi) + ", " +
                         std::to_string(bj) + "); grid_map marks no data with NaN");
      if (std::isfinite(v)) ++finite;
      out.at(c, r) = static_cast<double>(v) + shift_z;
    }
  }
  if (finite == 0) throw InputError("layer '" + layer + "' holds no finite value (all NaN)");
  return out;
}

}  // namespace lava
