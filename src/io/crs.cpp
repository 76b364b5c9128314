#include "lava_forecast/io/crs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <cpl_conv.h>
#include <cpl_string.h>
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <gdalwarper.h>
#include <ogr_spatialref.h>

#include "gdal_session.hpp"

#include "lava_forecast/core/number_text.hpp"

namespace lava {
namespace {

using gdal::DatasetPtr;
using gdal::QuietErrors;

std::string shorten(const std::string& s) {
  std::string one_line = s;
  for (char& c : one_line)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  return one_line.size() > 80 ? one_line.substr(0, 77) + "..." : one_line;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}


std::shared_ptr<OGRSpatialReference> fromUserInput(const std::string& text) {
  auto srs = std::make_shared<OGRSpatialReference>();
  if (srs->SetFromUserInput(text.c_str(), OGRSpatialReference::SET_FROM_USER_INPUT_LIMITATIONS_get()) != OGRERR_NONE)
    return nullptr;
  srs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return srs;
}

/// A north-up MEM dataset of `geo` in `crs`, one Float64 band with NaN as nodata, holding `values` (or NaN).
DatasetPtr memDataset(const RasterGeometry& geo, const Crs& crs, const std::vector<double>* values,
                      const char* what) {
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("MEM");
  if (!drv) throw InputError(std::string(what) + ": this GDAL has no MEM driver");
  DatasetPtr ds(drv->Create("", geo.cols, geo.rows, 1, GDT_Float64, nullptr));
  if (!ds) throw InputError(std::string(what) + ": " + QuietErrors::message());
  double gt[6] = {geo.x_min, geo.dx, 0.0, geo.y_max, 0.0, -geo.dy};
  ds->SetGeoTransform(gt);
  ds->SetSpatialRef(&crs.srs());
  GDALRasterBand* band = ds->GetRasterBand(1);
  band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  std::vector<double> nan;
  if (!values) nan.assign(geo.size(), std::numeric_limits<double>::quiet_NaN());
  const std::vector<double>& v = values ? *values : nan;
  if (band->RasterIO(GF_Write, 0, 0, geo.cols, geo.rows, const_cast<double*>(v.data()), geo.cols, geo.rows,
                     GDT_Float64, 0, 0, nullptr) != CE_None)
    throw InputError(std::string(what) + ": " + QuietErrors::message());
  return ds;
}

struct TransformerCloser {
  void operator()(void* t) const {
    if (t) GDALDestroyGenImgProjTransformer(t);
  }
};
using TransformerPtr = std::unique_ptr<void, TransformerCloser>;

}  // namespace

// ---------------------------------------------------------------------------------------------------- Crs --

Crs Crs::parse(const std::string& text_in) {
  gdal::ensureRegistered();
  QuietErrors errors;
  const std::string text = trim(text_in);
  if (text.empty()) throw InputError("empty CRS");
  std::shared_ptr<OGRSpatialReference> srs = fromUserInput(text);
  if (!srs) {
    const std::string why = QuietErrors::failed() ? QuietErrors::message()
                                                  : "not an EPSG code, WKT or PROJ string that GDAL knows";
    throw InputError("invalid CRS '" + shorten(text) + "': " + why);
  }
  if (!srs->IsGeographic() && !srs->IsProjected())
    throw InputError("CRS '" + shorten(text) + "' is neither geographic nor projected: a map needs horizontal "
                     "coordinates (longitude/latitude or easting/northing)");
  return Crs(std::move(srs));
}

Crs Crs::wgs84() {
  static const std::string kText = "EPSG:4326";
  return parse(kText);
}

Crs Crs::utm(int zone, bool north) {
  if (zone < 1 || zone > 60) throw InputError("UTM zone " + std::to_string(zone) + " is not in 1..60");
  return parse("EPSG:" + std::to_string((north ? 32600 : 32700) + zone));
}

bool Crs::isGeographic() const { return srs_->IsGeographic(); }
bool Crs::isProjected() const { return srs_->IsProjected(); }

double Crs::linearUnitMetres() const { return isProjected() ? srs_->GetLinearUnits() : 0.0; }

std::string Crs::unitName() const {
  const char* n = nullptr;
  if (isProjected()) srs_->GetLinearUnits(&n);
  else srs_->GetAngularUnits(&n);
  return n && *n ? n : "unknown unit";
}

std::string Crs::name() const {
  const char* n = srs_->GetName();
  return n && *n ? n : "unnamed CRS";
}

std::string Crs::wkt() const {
  char* w = nullptr;
  srs_->exportToWkt(&w);
  std::string out = w ? w : "";
  CPLFree(w);
  return out;
}

Crs Crs::inMetres() const {
  QuietErrors errors;
  if (!isProjected()) throw InputError("CRS '" + name() + "' is not projected: its axes have no linear unit");
  if (linearUnitMetres() == 1.0) return *this;
  std::shared_ptr<OGRSpatialReference> m(srs_->Clone());
  if (m->SetLinearUnitsAndUpdateParameters(SRS_UL_METER, 1.0, "EPSG", "9001") != OGRERR_NONE ||
      m->GetLinearUnits() != 1.0)
    throw InputError("cannot express CRS '" + name() + "' (" + unitName() + ") in metres: " + QuietErrors::message());
  m->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return Crs(std::move(m));
}

bool Crs::sameAs(const Crs& other) const {
  static const char* const kOptions[] = {"IGNORE_DATA_AXIS_TO_SRS_AXIS_MAPPING=YES",
                                         "CRITERION=EQUIVALENT_EXCEPT_AXIS_ORDER_GEOGCRS", nullptr};
  QuietErrors errors;
  return srs_->IsSame(other.srs_.get(), kOptions) != 0;
}

bool sameCrs(const std::string& a, const std::string& b) { return Crs::parse(a).sameAs(Crs::parse(b)); }

// ------------------------------------------------------------------------------------------------ UTM zones --

int utmZone(double lon, double lat) {
  if (!std::isfinite(lon) || !std::isfinite(lat) || std::abs(lat) > 90.0)
    throw InputError("longitude/latitude (" + numberText(lon) + ", " + numberText(lat) + ") [deg] is not on the globe");
  double l = std::fmod(lon + 180.0, 360.0);
  if (l < 0) l += 360.0;
  l -= 180.0;  // [-180, 180)
  int zone = std::min(60, static_cast<int>(std::floor((l + 180.0) / 6.0)) + 1);
  if (lat >= 56.0 && lat < 64.0 && l >= 3.0 && l < 12.0) zone = 32;  // south-western Norway
  if (lat >= 72.0 && lat < 84.0 && l >= 0.0 && l < 42.0)             // Svalbard: odd zones 31-37
    zone = l < 9.0 ? 31 : l < 21.0 ? 33 : l < 33.0 ? 35 : 37;
  return zone;
}

int utmEpsg(double lon, double lat) { return (lat >= 0.0 ? 32600 : 32700) + utmZone(lon, lat); }

// ------------------------------------------------------------------------------------------- CrsTransform --

void CrsTransform::Destroy::operator()(OGRCoordinateTransformation* t) const {
  OGRCoordinateTransformation::DestroyCT(t);
}

CrsTransform::CrsTransform(const Crs& from, const Crs& to) : from_(from), to_(to) {
  QuietErrors errors;
  t_.reset(OGRCreateCoordinateTransformation(&from.srs(), &to.srs()));
  if (!t_)
    throw InputError("no coordinate operation from '" + from.name() + "' to '" + to.name() +
                     "': " + QuietErrors::message());
}

CrsTransform::~CrsTransform() = default;
CrsTransform::CrsTransform(CrsTransform&&) noexcept = default;
CrsTransform& CrsTransform::operator=(CrsTransform&&) noexcept = default;

Vec2 CrsTransform::apply(Vec2 p) const {
  QuietErrors errors;
  double x = p.x, y = p.y;
  if (!std::isfinite(x) || !std::isfinite(y) || !t_->Transform(1, &x, &y) || !std::isfinite(x) || !std::isfinite(y))
    throw InputError("cannot transform (" + numberText(p.x) + ", " + numberText(p.y) + ") from '" + from_.name() + "' to '" +
                     to_.name() + "'");
  return {x, y};
}

bool CrsTransform::apply(std::vector<Vec2>& points) const {
  QuietErrors errors;
  bool ok = true;
  for (Vec2& p : points) {
    double x = p.x, y = p.y;
    if (t_->Transform(1, &x, &y) && std::isfinite(x) && std::isfinite(y)) p = {x, y};
    else ok = false;
  }
  return ok;
}

Extent transformedExtent(const RasterGeometry& g, const CrsTransform& t) {
  constexpr int kPerEdge = 32;
  std::vector<double> xs, ys;
  for (int i = 0; i <= kPerEdge; ++i) {
    const double f = static_cast<double>(i) / kPerEdge;
    const double x = g.x_min + f * (g.xMax() - g.x_min), y = g.yMin() + f * (g.y_max - g.yMin());
    xs.insert(xs.end(), {x, x, g.x_min, g.xMax()});
    ys.insert(ys.end(), {g.yMin(), g.y_max, y, y});
  }
  Extent e{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  bool any = false;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    Vec2 p{xs[i], ys[i]};
    try {
      p = t.apply(p);
    } catch (const InputError&) {
      continue;
    }
    any = true;
    e.x_min = std::min(e.x_min, p.x);
    e.x_max = std::max(e.x_max, p.x);
    e.y_min = std::min(e.y_min, p.y);
    e.y_max = std::max(e.y_max, p.y);
  }
  if (!any)
    throw InputError("the extent x " + numberText(g.x_min) + " .. " + numberText(g.xMax()) + ", y " + numberText(g.yMin()) + " .. " +
                     numberText(g.y_max) + " cannot be transformed from '" + t.from().name() + "' to '" + t.to().name() + "'");
  return e;
}

// ---------------------------------------------------------------------------------------------- warping --

RasterGeometry suggestedWarpGrid(const RasterGeometry& src, const Crs& to) {
  gdal::ensureRegistered();
  QuietErrors errors;
  const char* what = "cannot plan the warp";
  if (src.crs.empty()) throw InputError(std::string(what) + ": the source raster has no CRS");
  const Crs from = Crs::parse(src.crs);
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("MEM");
  if (!drv) throw InputError(std::string(what) + ": this GDAL has no MEM driver");
  DatasetPtr ds(drv->Create("", src.cols, src.rows, 0, GDT_Byte, nullptr));  // geometry only, no pixels
  if (!ds) throw InputError(std::string(what) + ": " + QuietErrors::message());
  double gt[6] = {src.x_min, src.dx, 0.0, src.y_max, 0.0, -src.dy};
  ds->SetGeoTransform(gt);
  ds->SetSpatialRef(&from.srs());
  const std::string dst_srs = "DST_SRS=" + to.wkt();
  const char* const options[] = {dst_srs.c_str(), nullptr};
  TransformerPtr arg(GDALCreateGenImgProjTransformer2(GDALDataset::ToHandle(ds.get()), nullptr,
                                                       const_cast<char**>(options)));
  if (!arg) throw InputError(std::string(what) + " from '" + from.name() + "' to '" + to.name() + "': " +
                             QuietErrors::message());
  double out_gt[6], extent[4];
  int px = 0, lines = 0;
  if (GDALSuggestedWarpOutput2(GDALDataset::ToHandle(ds.get()), GDALGenImgProjTransform, arg.get(), out_gt, &px,
                               &lines, extent, 0) != CE_None)
    throw InputError(std::string(what) + " from '" + from.name() + "' to '" + to.name() + "': " +
                     QuietErrors::message());
  double res = std::abs(out_gt[1]);
  if (!(res > 0) || !std::isfinite(res)) throw InputError(std::string(what) + ": GDAL suggests no cell size");
  const double p = std::pow(10.0, std::floor(std::log10(res)) - 2.0);
  res = std::round(res / p) * p;
  RasterGeometry g;
  g.dx = g.dy = res;
  g.x_min = std::floor(extent[0] / res) * res;
  g.y_max = std::ceil(extent[3] / res) * res;
  g.cols = std::max(1, static_cast<int>(std::lround((std::ceil(extent[2] / res) * res - g.x_min) / res)));
  g.rows = std::max(1, static_cast<int>(std::lround((g.y_max - std::floor(extent[1] / res) * res) / res)));
  g.crs = to.wkt();
  return g;
}

Grid<double> warpGrid(const Grid<double>& src, const RasterGeometry& target) {
  gdal::ensureRegistered();
  QuietErrors errors;
  const char* what = "cannot warp the raster";
  if (src.geo.crs.empty()) throw InputError(std::string(what) + ": the source raster has no CRS");
  if (target.crs.empty()) throw InputError(std::string(what) + ": the target grid has no CRS");
  if (src.data.size() != src.geo.size() || src.geo.size() == 0 || target.size() == 0)
    throw InputError(std::string(what) + ": an empty grid, or data that does not match its size");
  const Crs from = Crs::parse(src.geo.crs), to = Crs::parse(target.crs);
  DatasetPtr s = memDataset(src.geo, from, &src.data, what);
  DatasetPtr d = memDataset(target, to, nullptr, what);
  TransformerPtr arg(GDALCreateGenImgProjTransformer2(GDALDataset::ToHandle(s.get()), GDALDataset::ToHandle(d.get()),
                                                       nullptr));
  if (!arg) throw InputError(std::string(what) + " from '" + from.name() + "' to '" + to.name() + "': " +
                             QuietErrors::message());

  GDALWarpOptions* o = GDALCreateWarpOptions();
  o->hSrcDS = GDALDataset::ToHandle(s.get());
  o->hDstDS = GDALDataset::ToHandle(d.get());
  o->nBandCount = 1;
  o->panSrcBands = static_cast<int*>(CPLMalloc(sizeof(int)));
  o->panDstBands = static_cast<int*>(CPLMalloc(sizeof(int)));
  o->panSrcBands[0] = o->panDstBands[0] = 1;
  o->padfSrcNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double)));
  o->padfDstNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double)));
  o->padfSrcNoDataReal[0] = o->padfDstNoDataReal[0] = std::numeric_limits<double>::quiet_NaN();
  o->eResampleAlg = GRA_Bilinear;
  o->eWorkingDataType = GDT_Float64;
  o->pfnTransformer = GDALGenImgProjTransform;
  o->pTransformerArg = arg.get();
  o->papszWarpOptions = CSLSetNameValue(o->papszWarpOptions, "INIT_DEST", "NO_DATA");
  CPLErr err;
  {
    GDALWarpOperation op;
    err = op.Initialize(o);
    if (err == CE_None) err = op.ChunkAndWarpImage(0, 0, target.cols, target.rows);
  }
  o->pTransformerArg = nullptr;  // owned by `arg`
  GDALDestroyWarpOptions(o);
  if (err != CE_None)
    throw InputError(std::string(what) + " from '" + from.name() + "' to '" + to.name() + "': " +
                     QuietErrors::message());

  Grid<double> out(target, 0.0);
  if (d->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, target.cols, target.rows, out.data.data(), target.cols,
                                    target.rows, GDT_Float64, 0, 0, nullptr) != CE_None)
    throw InputError(std::string(what) + ": " + QuietErrors::message());
  return out;
}

}  // namespace lava
