// Helpers of the GIS product tests: forecasts with known footprints on a UTM grid, and reading products back
// through OGR.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gdal_priv.h>
#include <ogr_geometry.h>
#include <ogrsf_frmts.h>

#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava_test {

/// 30 x 20 cells of 10 m at 562000 E / 5116000 N (south-west corner) in UTM 10N (EPSG:32610).
inline lava::RasterGeometry utmGrid(int cols = 30, int rows = 20) {
  lava::RasterGeometry g;
  g.cols = cols;
  g.rows = rows;
  g.dx = g.dy = 10.0;
  g.x_min = 562000.0;
  g.y_max = 5116000.0 + rows * 10.0;
  g.crs = "EPSG:32610";
  return g;
}

/// Fields whose max thickness (and thickness) is `inside(c, r)` ? 1 m : 0, arrival time = 6 s per m from
/// `from` where inside, NaN elsewhere.
template <class Inside>
lava::ForecastFields fieldsWhere(const lava::RasterGeometry& g, Inside inside, lava::Vec2 from = {562050, 5116050}) {
  lava::ForecastFields f;
  f.thickness = f.max_thickness = lava::Grid<float>(g, 0.0f);
  f.arrival_time = lava::Grid<float>::filledNaN(g);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (inside(c, r)) {
        f.thickness.at(c, r) = f.max_thickness.at(c, r) = 1.0f;
        f.arrival_time.at(c, r) =
            static_cast<float>(6.0 * std::hypot(g.cellCentreX(c) - from.x, g.cellCentreY(r) - from.y));
      }
  return f;
}

struct OgrCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
using OgrDataset = std::unique_ptr<GDALDataset, OgrCloser>;

inline OgrDataset openVector(const std::string& path) {
  GDALAllRegister();
  return OgrDataset(
      static_cast<GDALDataset*>(GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
}

/// Inside the polygon: inside its exterior ring and no hole (no GEOS needed).
inline bool inPolygon(const OGRPolygon& p, double x, double y) {
  OGRPoint pt(x, y);
  if (!p.getExteriorRing()->isPointInRing(&pt, FALSE)) return false;
  for (int i = 0; i < p.getNumInteriorRings(); ++i)
    if (p.getInteriorRing(i)->isPointInRing(&pt, FALSE)) return false;
  return true;
}

inline bool inAny(const OGRGeometry& g, double x, double y) {
  if (wkbFlatten(g.getGeometryType()) == wkbPolygon) return inPolygon(*g.toPolygon(), x, y);
  const OGRGeometryCollection* c = g.toGeometryCollection();
  for (int i = 0; i < c->getNumGeometries(); ++i)
    if (inAny(*c->getGeometryRef(i), x, y)) return true;
  return false;
}

}  // namespace lava_test
