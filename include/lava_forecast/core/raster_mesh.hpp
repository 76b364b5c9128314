// Triangle meshes of the terrain and of the lava surface, decimated for a viewer (rviz draws a few 1e5 triangles
// smoothly on a laptop; the St Helens crop has 1.5e5 cells).
#pragma once

#include <cstdint>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

struct TriangleMesh {
  struct Vertex {
    double x, y, z;  ///< map coordinates and elevation [m]
    double value;    ///< what the mesh is coloured by: hillshade [0, 1] (terrain) or thickness [m] (lava)
  };
  std::vector<Vertex> vertices;
  std::vector<std::uint32_t> triangles;  ///< three vertex indices per triangle, counter-clockwise seen from above
  std::size_t triangleCount() const { return triangles.size() / 3; }
};

/// Whole-cell stride that keeps a `cols` x `rows` grid within `max_vertices` vertices (at least 1).
int meshStride(int cols, int rows, std::size_t max_vertices);

/// The terrain at the cell centres of every `stride`-th row and column, shaded by hillshade(); quads with a
/// corner on no data are left out.
TriangleMesh terrainMesh(const Terrain& terrain, std::size_t max_vertices);

/// The lava surface: bed + thickness at the same decimated nodes, each node taking the largest thickness [m] of
/// the stride x stride block it stands for (thin flows do not vanish between nodes). A quad is drawn when any
/// corner reaches `min_thickness` [m]; its other corners lie on the bed, so the edge drapes onto the terrain.
/// `thickness` must share the terrain's grid.
TriangleMesh lavaSurfaceMesh(const Terrain& terrain, const Grid<float>& thickness, double min_thickness,
                             std::size_t max_vertices);

}  // namespace lava
