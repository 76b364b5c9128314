// The vector products (io/gis_vectors.hpp): GeoPackage polygons that enclose exactly the cells at or above the
// threshold, probability classes, isochrones with their times, vents with their rates, QGIS styles, and KMZ
// coordinates that are the grid's corners transformed to WGS 84.
#include <gtest/gtest.h>

#include <cpl_minixml.h>
#include <cpl_string.h>

#include <cmath>
#include <map>
#include <set>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/gis_vectors.hpp"
#include "gis_test_support.hpp"
#include "test_support.hpp"

using namespace lava_test;

namespace {

constexpr double kStart = 1797516300.0;  // 2026-12-17T14:05:00Z

/// An irregular footprint: a ring (with a hole of one cell) and a blob touching it only at a corner, so that
/// 4-connectivity, holes and several polygons are all exercised.
bool irregular(int c, int r) {
  const bool ring = c >= 3 && c <= 9 && r >= 3 && r <= 8 && !(c == 6 && r == 5);
  const bool blob = (c >= 10 && c <= 14 && r >= 9 && r <= 12) || (c == 15 && r == 11);
  return ring || blob;
}

std::vector<lava::Vent> oneVent() {
  lava::Vent v;
  v.id = "crater";
  v.position = {562065.0, 5116105.0};
  v.rate = lava::RateSchedule::constant(50.0);
  v.rate_stddev = 5.0;
  return {v};
}

OGRFeature* featureWhere(OGRLayer* l, const char* field, const std::string& value) {
  l->ResetReading();
  while (OGRFeature* f = l->GetNextFeature()) {
    if (value == f->GetFieldAsString(field)) return f;
    OGRFeature::DestroyFeature(f);
  }
  return nullptr;
}

}  // namespace

TEST(GeoPackage, PolygonsEncloseExactlyTheCellsAtTheThreshold) {
  if (!lava::geoPackageAvailable()) GTEST_SKIP() << "this GDAL build has no GPKG driver";
  ScratchDir dir;
  const lava::RasterGeometry g = utmGrid();
  lava::ForecastFields f = fieldsWhere(g, irregular);
  f.max_thickness.at(20, 2) = 0.0999f;  // just below the threshold: outside
  f.max_thickness.at(21, 2) = 0.1f;     // at it: inside
  lava::ForecastVectors v = lava::forecastVectors(f, nullptr, oneVent(), 0.1, kStart, 600);
  v.grid.crs = g.crs;
  const std::string path = dir / "forecast.gpkg";
  lava::writeGeoPackage(path, v);

  OgrDataset ds = openVector(path);
  ASSERT_TRUE(ds) << path;
  OGRLayer* l = ds->GetLayerByName("inundation");
  ASSERT_TRUE(l);
  ASSERT_EQ(l->GetFeatureCount(), 1) << "an isothermal forecast has one area: the flow field";
  OGRFeature* feat = featureWhere(l, "kind", "flow_field");
  ASSERT_TRUE(feat);
  const OGRGeometry* geom = feat->GetGeometryRef();
  ASSERT_TRUE(geom);
  EXPECT_EQ(wkbFlatten(geom->getGeometryType()), wkbMultiPolygon);
  EXPECT_EQ(geom->toMultiPolygon()->getNumGeometries(), 3) << "the ring, the blob (corner contact only), cell 21,2";
  int cells = 0, wrong = 0;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const bool in = irregular(c, r) || (c == 21 && r == 2);
      cells += in;
      if (inAny(*geom, g.cellCentreX(c), g.cellCentreY(r)) != in) ++wrong;
    }
  EXPECT_EQ(wrong, 0) << "cell centres on the wrong side of the polygons";
  const double area = geom->toMultiPolygon()->get_Area();
  EXPECT_NEAR(area, cells * g.cellArea(), 1e-6) << "polygons are cell-exact: no ring cuts a cell";
  EXPECT_DOUBLE_EQ(feat->GetFieldAsDouble("area_m2"), area);
  EXPECT_DOUBLE_EQ(feat->GetFieldAsDouble("threshold_m"), 0.1);
  EXPECT_STREQ(feat->GetFieldAsString("start_utc"), "2026-12-17T14:05:00Z");
  EXPECT_STREQ(feat->GetFieldAsString("end_utc"), "2026-12-17T14:15:00Z");
  OGRFeature::DestroyFeature(feat);
  const OGRSpatialReference* srs = l->GetSpatialRef();
  ASSERT_TRUE(srs);
  EXPECT_STREQ(srs->GetAuthorityCode(nullptr), "32610");
}

TEST(GeoPackage, IsochronesCarryTheirTimesAndVentsTheirRates) {
  if (!lava::geoPackageAvailable()) GTEST_SKIP() << "this GDAL build has no GPKG driver";
  ScratchDir dir;
  const lava::RasterGeometry g = utmGrid();
  // Arrival 6 s per m from (562050, 5116050) over a disc of 150 m: the 5 min isochrone is the circle of 50 m.
  const lava::ForecastFields f =
      fieldsWhere(g, [&](int c, int r) { return std::hypot(g.cellCentreX(c) - 562050, g.cellCentreY(r) - 5116050) < 150; });
  lava::ForecastVectors v = lava::forecastVectors(f, nullptr, oneVent(), 0.1, kStart, 1800);  // 5 min steps
  v.grid.crs = g.crs;
  lava::writeGeoPackage(dir / "f.gpkg", v);
  OgrDataset ds = openVector(dir / "f.gpkg");
  ASSERT_TRUE(ds);

  OGRLayer* iso = ds->GetLayerByName("isochrones");
  ASSERT_TRUE(iso);
  OGRFeature* five = featureWhere(iso, "label", "5 min");
  ASSERT_TRUE(five) << "no 5 min isochrone";
  EXPECT_DOUBLE_EQ(five->GetFieldAsDouble("arrival_s"), 300.0);
  EXPECT_STREQ(five->GetFieldAsString("arrival_utc"), "2026-12-17T14:10:00Z");
  const OGRMultiLineString* lines = five->GetGeometryRef()->toMultiLineString();
  double worst = 0;
  for (int i = 0; i < lines->getNumGeometries(); ++i) {
    const OGRLineString* ls = lines->getGeometryRef(i);
    for (int k = 0; k < ls->getNumPoints(); ++k)
      worst = std::max(worst, std::abs(std::hypot(ls->getX(k) - 562050, ls->getY(k) - 5116050) - 50.0));
  }
  EXPECT_LT(worst, 5.0) << "the 300 s line should lie 50 m from the source (6 s/m), within half a cell";
  OGRFeature::DestroyFeature(five);

  OGRLayer* vents = ds->GetLayerByName("vents");
  ASSERT_TRUE(vents);
  ASSERT_EQ(vents->GetFeatureCount(), 1);
  OGRFeature* vent = featureWhere(vents, "vent_id", "crater");
  ASSERT_TRUE(vent);
  EXPECT_DOUBLE_EQ(vent->GetFieldAsDouble("rate_m3_s"), 50.0);
  EXPECT_DOUBLE_EQ(vent->GetFieldAsDouble("rate_stddev_m3_s"), 5.0);
  EXPECT_TRUE(vent->IsFieldNull(vent->GetFieldIndex("temperature_k"))) << "no temperature given: null";
  const OGRPoint* p = vent->GetGeometryRef()->toPoint();
  EXPECT_DOUBLE_EQ(p->getX(), 562065.0);
  EXPECT_DOUBLE_EQ(p->getY(), 5116105.0);
  OGRFeature::DestroyFeature(vent);
}

TEST(GeoPackage, EnsemblesGetNestedProbabilityClassesAndThermalForecastsTheirRock) {
  if (!lava::geoPackageAvailable()) GTEST_SKIP() << "this GDAL build has no GPKG driver";
  ScratchDir dir;
  const lava::RasterGeometry g = utmGrid();
  lava::ForecastFields f = fieldsWhere(g, [](int c, int r) { return c < 12 && r < 10; });
  // Thermal: the western half of the flow turned to rock, the eastern half still molten at the end.
  f.solidified_thickness = lava::Grid<float>(g, 0.0f);
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 6; ++c) f.solidified_thickness.at(c, r) = 2.0f, f.thickness.at(c, r) = 0.0f;
  lava::EnsembleResult e;
  e.draws.resize(3);
  e.fields.inundation_probability = lava::Grid<float>(g, 0.0f);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      e.fields.inundation_probability.at(c, r) = c < 4 ? 1.0f : c < 8 ? 2.0f / 3 : c < 12 ? 1.0f / 3 : 0.0f;
  lava::ForecastVectors v = lava::forecastVectors(f, &e, oneVent(), 0.1, kStart, 600);
  v.grid.crs = g.crs;
  lava::writeGeoPackage(dir / "f.gpkg", v);
  OgrDataset ds = openVector(dir / "f.gpkg");
  ASSERT_TRUE(ds);

  OGRLayer* inundation = ds->GetLayerByName("inundation");
  std::map<std::string, double> area;
  for (auto& feat : *inundation) area[feat->GetFieldAsString("kind")] = feat->GetFieldAsDouble("area_m2");
  EXPECT_DOUBLE_EQ(area["flow_field"], 120 * 100.0);
  EXPECT_DOUBLE_EQ(area["solidified"], 60 * 100.0);
  EXPECT_DOUBLE_EQ(area["molten"], 60 * 100.0);

  OGRLayer* prob = ds->GetLayerByName("inundation_probability");
  ASSERT_TRUE(prob);
  std::map<double, double> by_class;
  for (auto& feat : *prob) {
    by_class[feat->GetFieldAsDouble("probability_min")] = feat->GetFieldAsDouble("area_m2");
    EXPECT_EQ(feat->GetFieldAsInteger("members"), 3);
  }
  EXPECT_DOUBLE_EQ(by_class[0.1], 12 * 20 * 100.0) << "P >= 10%: 1/3, 2/3 and 1";
  EXPECT_DOUBLE_EQ(by_class[0.5], 8 * 20 * 100.0) << "P >= 50%: 2/3 and 1";
  EXPECT_DOUBLE_EQ(by_class[0.9], 4 * 20 * 100.0) << "P >= 90%: 1";
}

TEST(GeoPackage, StylesForQgisAreThereAndParse) {
  if (!lava::geoPackageAvailable()) GTEST_SKIP() << "this GDAL build has no GPKG driver";
  ScratchDir dir;
  const lava::RasterGeometry g = utmGrid();
  lava::ForecastVectors v =
      lava::forecastVectors(fieldsWhere(g, [](int c, int) { return c < 5; }), nullptr, oneVent(), 0.1, kStart, 600);
  v.grid.crs = g.crs;
  lava::writeGeoPackage(dir / "f.gpkg", v);
  OgrDataset ds = openVector(dir / "f.gpkg");
  ASSERT_TRUE(ds);
  OGRLayer* styles = ds->GetLayerByName("layer_styles");
  ASSERT_TRUE(styles) << "no layer_styles table";
  std::set<std::string> styled;
  for (auto& f : *styles) {
    const std::string table = f->GetFieldAsString("f_table_name");
    styled.insert(table);
    EXPECT_TRUE(ds->GetLayerByName(table.c_str())) << table;
    EXPECT_STREQ(f->GetFieldAsString("f_geometry_column"), "geom");
    EXPECT_EQ(f->GetFieldAsInteger("useAsDefault"), 1);
    for (const char* col : {"styleQML", "styleSLD"}) {
      CPLXMLNode* xml = CPLParseXMLString(f->GetFieldAsString(col));
      EXPECT_TRUE(xml) << table << " " << col << " is not XML";
      CPLDestroyXMLNode(xml);
    }
    EXPECT_NE(std::string(f->GetFieldAsString("styleQML")).find("<renderer-v2"), std::string::npos) << table;
  }
  EXPECT_EQ(styled, (std::set<std::string>{"inundation", "isochrones", "vents"}));
}

TEST(Kml, CoordinatesAreTheGridCornersInWgs84) {
  if (lava::kmlExtension().empty()) GTEST_SKIP() << "this GDAL build has neither the LIBKML nor the KML driver";
  ScratchDir dir;
  const lava::RasterGeometry g = utmGrid();
  lava::ForecastVectors v =
      lava::forecastVectors(fieldsWhere(g, [](int, int) { return true; }), nullptr, oneVent(), 0.1, kStart, 600);
  v.grid.crs = g.crs;
  const std::string path = dir / "forecast.kmz";
  lava::writeKml(path, v);

  // The corners of the grid, transformed here by OGR from UTM 10N.
  OGRSpatialReference utm, wgs;
  utm.importFromEPSG(32610);
  wgs.SetWellKnownGeogCS("WGS84");
  utm.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  wgs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(&utm, &wgs));
  ASSERT_TRUE(ct);
  std::vector<std::pair<double, double>> corners;
  for (double x : {g.x_min, g.xMax()})
    for (double y : {g.yMin(), g.y_max}) {
      double lon = x, lat = y;
      ASSERT_TRUE(ct->Transform(1, &lon, &lat));
      corners.emplace_back(lon, lat);
    }

  // Read back as a KML document inside the zip, whichever driver wrote it.
  OgrDataset ds = openVector("/vsizip/" + path + "/doc.kml");
  ASSERT_TRUE(ds) << "forecast.kmz holds no doc.kml";
  OGRLayer* l = ds->GetLayerByName("inundation");
  ASSERT_TRUE(l);
  l->ResetReading();
  OGRFeature* f = l->GetNextFeature();
  ASSERT_TRUE(f);
  const OGRGeometry* geom = f->GetGeometryRef();
  ASSERT_TRUE(geom);
  const OGRPolygon* poly = wkbFlatten(geom->getGeometryType()) == wkbPolygon
                               ? geom->toPolygon()
                               : geom->toGeometryCollection()->getGeometryRef(0)->toPolygon();
  const OGRLinearRing* ring = poly->getExteriorRing();
  for (const auto& [lon, lat] : corners) {
    double best = 1e9;
    for (int k = 0; k < ring->getNumPoints(); ++k) best = std::min(best, std::hypot(ring->getX(k) - lon, ring->getY(k) - lat));
    EXPECT_LT(best, 1e-9) << "corner " << lon << ", " << lat << " is not a vertex of the KML polygon";
  }
  for (int k = 0; k < ring->getNumPoints(); ++k) {  // and nothing outside them: these are longitudes, latitudes
    EXPECT_GT(ring->getX(k), -123.5);
    EXPECT_LT(ring->getX(k), -121.5);
    EXPECT_GT(ring->getY(k), 46.0);
    EXPECT_LT(ring->getY(k), 46.4);
  }
  OGRFeature::DestroyFeature(f);

  OGRLayer* vents = ds->GetLayerByName("vents");
  ASSERT_TRUE(vents);
  vents->ResetReading();
  OGRFeature* vent = vents->GetNextFeature();
  ASSERT_TRUE(vent);
  double lon = 562065.0, lat = 5116105.0;
  ASSERT_TRUE(ct->Transform(1, &lon, &lat));
  EXPECT_NEAR(vent->GetGeometryRef()->toPoint()->getX(), lon, 1e-9);
  EXPECT_NEAR(vent->GetGeometryRef()->toPoint()->getY(), lat, 1e-9);
  EXPECT_STREQ(vent->GetFieldAsString("Name"), "crater");
  OGRFeature::DestroyFeature(vent);
}

TEST(Kml, WithoutACrsItIsRefusedByName) {
  if (lava::kmlExtension().empty()) GTEST_SKIP() << "this GDAL build has neither the LIBKML nor the KML driver";
  ScratchDir dir;
  lava::RasterGeometry g = utmGrid();
  g.crs.clear();
  const lava::ForecastVectors v =
      lava::forecastVectors(fieldsWhere(g, [](int, int) { return true; }), nullptr, {}, 0.1, kStart, 600);
  try {
    lava::writeKml(dir / "f.kmz", v);
    FAIL() << "a KML without a CRS was written";
  } catch (const lava::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no CRS"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "f.kmz"));
}
