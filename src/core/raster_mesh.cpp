#include "lava_forecast/core/raster_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lava_forecast/core/colour_map.hpp"

namespace lava {

int meshStride(int cols, int rows, std::size_t max_vertices) {
  int s = 1;
  auto count = [&](int k) { return static_cast<std::size_t>((cols + k - 1) / k) * static_cast<std::size_t>((rows + k - 1) / k); };
  while (count(s) > std::max<std::size_t>(max_vertices, 4)) ++s;
  return s;
}

namespace {

/// Nodes at every stride-th cell; `node(c, r, z, value)` returns false to leave a node out. Quads whose four
/// corners exist and pass `keep` become two triangles.
template <class Node, class Keep>
TriangleMesh gridMesh(const RasterGeometry& g, int s, Node&& node, Keep&& keep) {
  TriangleMesh m;
  const int nc = (g.cols + s - 1) / s, nr = (g.rows + s - 1) / s;
  std::vector<std::int64_t> index(static_cast<std::size_t>(nc) * nr, -1);
  for (int j = 0; j < nr; ++j)
    for (int i = 0; i < nc; ++i) {
      double z, v;
      const int c = i * s, r = j * s;
      if (!node(c, r, z, v)) continue;
      index[static_cast<std::size_t>(j) * nc + i] = static_cast<std::int64_t>(m.vertices.size());
      m.vertices.push_back({g.cellCentreX(c), g.cellCentreY(r), z, v});
    }
  for (int j = 0; j + 1 < nr; ++j)
    for (int i = 0; i + 1 < nc; ++i) {
      // North-west, north-east, south-east, south-west: rows grow southwards.
      const std::int64_t a = index[static_cast<std::size_t>(j) * nc + i], b = index[static_cast<std::size_t>(j) * nc + i + 1];
      const std::int64_t d = index[static_cast<std::size_t>(j + 1) * nc + i + 1], e = index[static_cast<std::size_t>(j + 1) * nc + i];
      if (a < 0 || b < 0 || d < 0 || e < 0 || !keep(a, b, d, e, m)) continue;
      for (std::int64_t k : {e, d, b, e, b, a}) m.triangles.push_back(static_cast<std::uint32_t>(k));  // CCW from above
    }
  return m;
}

}  // namespace

TriangleMesh terrainMesh(const Terrain& t, std::size_t max_vertices) {
  const Grid<double>& z = t.elevation();
  const int s = meshStride(z.geo.cols, z.geo.rows, max_vertices);
  return gridMesh(
      z.geo, s,
      [&](int c, int r, double& zz, double& v) {
        zz = z.at(c, r);
        v = hillshade(z, c, r);
        return std::isfinite(zz);
      },
      [](std::int64_t, std::int64_t, std::int64_t, std::int64_t, const TriangleMesh&) { return true; });
}

TriangleMesh lavaSurfaceMesh(const Terrain& t, const Grid<float>& h, double min_thickness, std::size_t max_vertices) {
  const Grid<double>& z = t.elevation();
  if (!h.geo.sameGrid(z.geo)) throw std::invalid_argument("lavaSurfaceMesh: the thickness is not on the terrain's grid");
  const int s = meshStride(z.geo.cols, z.geo.rows, max_vertices);
  return gridMesh(
      z.geo, s,
      [&](int c, int r, double& zz, double& v) {
        zz = z.at(c, r);
        v = 0;
        for (int rr = r; rr < std::min(r + s, z.geo.rows); ++rr)
          for (int cc = c; cc < std::min(c + s, z.geo.cols); ++cc) {
            const double hv = h.at(cc, rr);
            if (std::isfinite(hv)) v = std::max(v, hv);
          }
        zz += v;
        return std::isfinite(zz);
      },
      [min_thickness](std::int64_t a, std::int64_t b, std::int64_t d, std::int64_t e, const TriangleMesh& m) {
        for (std::int64_t k : {a, b, d, e})
          if (m.vertices[k].value >= min_thickness) return true;
        return false;
      });
}

}  // namespace lava
