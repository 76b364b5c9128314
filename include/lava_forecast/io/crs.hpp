// Coordinate reference systems through GDAL/OGR: parse a CRS, compare two, ask what kind it is, transform points
// and warp rasters between CRSs. Axis order is always the GIS one: x = easting or longitude, y = northing or
// latitude, whatever the CRS's official order (EPSG:4326 is latitude first).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/types.hpp"

class OGRSpatialReference;
class OGRCoordinateTransformation;

namespace lava {

/// A parsed CRS. Cheap to copy: copies share the definition, so a Crs and its copies belong to one thread at a
/// time (OGR caches inside its objects even in const calls).
class Crs {
 public:
  /// "EPSG:n", WKT (1, 2 or ESRI's), a PROJ string, or anything else OGR's SetFromUserInput takes short of file
  /// names and URLs. Throws InputError "invalid CRS '<text>': <GDAL's reason>" (the text shortened to 80
  /// characters); an empty text is refused as "empty CRS".
  static Crs parse(const std::string& text);
  /// WGS 84 longitude/latitude [deg] (EPSG:4326).
  static Crs wgs84();
  /// WGS 84 / UTM `zone` (1..60), north or south: EPSG:326zz or 327zz.
  static Crs utm(int zone, bool north);

  bool isGeographic() const;
  bool isProjected() const;
  /// Metres per unit of the horizontal axes of a projected CRS (1 for metres, 0.3048006096 for US survey
  /// feet); 0 for a CRS without linear axes (geographic).
  double linearUnitMetres() const;
  /// The unit's name ("metre", "US survey foot"); "degree" for a geographic CRS.
  std::string unitName() const;
  /// The CRS's own name ("NAD27 / UTM zone 10N").
  std::string name() const;
  /// WKT, as GDAL writes it into files.
  std::string wkt() const;
  /// The same projected CRS with its axes in metres: false easting and northing converted, so that metre
  /// coordinates are the original ones times linearUnitMetres(). Throws InputError when OGR cannot do it.
  Crs inMetres() const;
  /// Same datum, projection, parameters and units (OGR's IsSame, names and axis order ignored).
  bool sameAs(const Crs& other) const;

  const OGRSpatialReference& srs() const { return *srs_; }

 private:
  explicit Crs(std::shared_ptr<const OGRSpatialReference> s) : srs_(std::move(s)) {}
  std::shared_ptr<const OGRSpatialReference> srs_;
};

/// Both texts parse (Crs::parse, which may throw) and name the same CRS (Crs::sameAs).
bool sameCrs(const std::string& a, const std::string& b);

/// The UTM zone (1..60) of a longitude [deg] (any multiple of 360 is folded into -180..180), with the Norway and
/// Svalbard exceptions of the latitude [deg]. Throws InputError when either is not finite or |lat| > 90.
int utmZone(double lon, double lat);
/// EPSG code of WGS 84 / UTM at (lon, lat) [deg]: 32600 + zone north of the equator, 32700 + zone south of it.
int utmEpsg(double lon, double lat);

/// Points from one CRS into another, by PROJ's best available operation for the pair (a datum shift included;
/// without PROJ's grids, a Helmert good to a few metres). Not thread-safe: one object per thread.
class CrsTransform {
 public:
  /// Throws InputError naming both CRSs when PROJ knows no operation between them.
  CrsTransform(const Crs& from, const Crs& to);
  ~CrsTransform();
  CrsTransform(CrsTransform&&) noexcept;
  CrsTransform& operator=(CrsTransform&&) noexcept;

  /// Throws InputError when the point lies outside the operation's domain (or is not finite).
  Vec2 apply(Vec2 p) const;
  /// Every point; false (and the points partly transformed) when one fails.
  bool apply(std::vector<Vec2>& points) const;

  const Crs& from() const { return from_; }
  const Crs& to() const { return to_; }

 private:
  struct Destroy {
    void operator()(OGRCoordinateTransformation* t) const;
  };
  Crs from_, to_;
  std::unique_ptr<OGRCoordinateTransformation, Destroy> t_;
};

/// An axis-aligned box [x_min, x_max] x [y_min, y_max] in some CRS's units.
struct Extent {
  double x_min = 0.0, y_min = 0.0, x_max = 0.0, y_max = 0.0;
};
/// The bounding box, in `t.to()`, of the extent of `g` (in `t.from()`): its boundary sampled at 32 points an
/// edge and transformed. Throws InputError when no boundary point can be transformed.
Extent transformedExtent(const RasterGeometry& g, const CrsTransform& t);

/// The grid a raster on `src` (src.crs names its CRS) becomes in `to`: GDAL's suggestion (GDALSuggestedWarpOutput2:
/// square cells keeping the source's number of cells along the diagonal), the cell size rounded to 3 significant
/// digits and the extent snapped outward to whole cells, crs = to.wkt().
RasterGeometry suggestedWarpGrid(const RasterGeometry& src, const Crs& to);

/// `src` resampled onto `target` by GDAL's warper (bilinear, exact transformer; src.geo.crs and target.crs must
/// both be set). NaN is no data on both sides: NaN source cells do not contribute (bilinear weights are
/// renormalised over valid neighbours), and target cells the source does not reach are NaN.
/// Throws InputError naming the problem (a CRS missing or invalid, GDAL's own failure).
Grid<double> warpGrid(const Grid<double>& src, const RasterGeometry& target);

}  // namespace lava
