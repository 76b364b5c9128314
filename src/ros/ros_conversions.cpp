#include "ros_conversions.hpp"

#include "lava_forecast/driver/resolution.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <sensor_msgs/PointField.h>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava::rosconv {

RasterGeometry geometryFromInfo(const nav_msgs::MapMetaData& info) {
  if (info.width == 0 || info.height == 0)
    throw InputError("map is empty (" + std::to_string(info.width) + " x " + std::to_string(info.height) + " cells)");
  constexpr uint32_t kMaxSide = std::numeric_limits<int>::max();
  if (info.width > kMaxSide || info.height > kMaxSide)
    throw InputError("map of " + std::to_string(info.width) + " x " + std::to_string(info.height) +
                     " cells: a side exceeds " + std::to_string(kMaxSide) + " cells");
  if (!std::isfinite(info.resolution) || !(info.resolution > 0))
    throw InputError("map resolution must be a positive number of metres per cell (got " + numberText(info.resolution) +
                     ")");
  const auto& p = info.origin.position;
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw InputError("map origin is not finite");
  const auto& q = info.origin.orientation;
  const double qn = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  // An all-zero quaternion (a default-constructed message) is taken as the identity.
  if (qn > 0 && (std::abs(q.x) + std::abs(q.y) + std::abs(q.z)) / qn > 1e-9)
    throw InputError("map origin is rotated: only axis-aligned grids are supported");
  RasterGeometry g;
  g.cols = static_cast<int>(info.width);
  g.rows = static_cast<int>(info.height);
  g.dx = g.dy = info.resolution;
  g.x_min = p.x;
  g.y_max = p.y + g.rows * g.dy;
  return g;
}

nav_msgs::MapMetaData infoFromGeometry(const RasterGeometry& g, const ros::Time& stamp) {
  nav_msgs::MapMetaData info;
  info.map_load_time = stamp;
  info.resolution = static_cast<float>(g.dx);
  info.width = static_cast<uint32_t>(g.cols);
  info.height = static_cast<uint32_t>(g.rows);
  info.origin.position.x = g.x_min;
  info.origin.position.y = g.yMin();
  info.origin.position.z = 0.0;
  info.origin.orientation.w = 1.0;
  return info;
}

namespace {
template <class T>
std::vector<float> flip(const Grid<T>& g) {
  const int cols = g.geo.cols, rows = g.geo.rows;
  std::vector<float> out(g.geo.size());
  for (int r = 0; r < rows; ++r) {
    const std::size_t dst = static_cast<std::size_t>(rows - 1 - r) * cols;
    for (int c = 0; c < cols; ++c) out[dst + c] = static_cast<float>(g.at(c, r));
  }
  return out;
}
}  // namespace

std::vector<float> toRosOrder(const Grid<float>& g) { return flip(g); }
std::vector<float> toRosOrder(const Grid<double>& g) { return flip(g); }

template <class T>
Grid<T> fromRosOrder(const RasterGeometry& geo, const std::vector<float>& v) {
  Grid<T> g(geo);
  for (int r = 0; r < geo.rows; ++r) {
    const std::size_t src = static_cast<std::size_t>(geo.rows - 1 - r) * geo.cols;
    for (int c = 0; c < geo.cols; ++c) g.at(c, r) = static_cast<T>(v[src + c]);
  }
  return g;
}
template Grid<float> fromRosOrder<float>(const RasterGeometry&, const std::vector<float>&);
template Grid<double> fromRosOrder<double>(const RasterGeometry&, const std::vector<float>&);

Grid<double> elevationFromMsg(const lava_forecast::TerrainMap& m) {
  RasterGeometry geo = geometryFromInfo(m.info);
  if (m.elevation.size() != geo.size())
    throw InputError("elevation has " + std::to_string(m.elevation.size()) + " values, width * height = " +
                     std::to_string(m.info.width) + " * " + std::to_string(m.info.height) + " = " +
                     std::to_string(geo.size()));
  geo.crs = m.crs;
  Grid<double> g = fromRosOrder<double>(geo, m.elevation);
  // NaN is "no data"; an infinite elevation is a broken survey, not a hole: the whole map is rejected.
  std::size_t finite = 0, infinite = 0, first_inf = 0;
  for (std::size_t i = 0; i < m.elevation.size(); ++i) {
    const float z = m.elevation[i];
    if (std::isfinite(z)) ++finite;
    else if (std::isinf(z) && infinite++ == 0) first_inf = i;
  }
  if (infinite > 0)
    throw InputError("elevation holds " + std::to_string(infinite) + " infinite value(s), the first at row " +
                     std::to_string(first_inf / m.info.width) + ", column " + std::to_string(first_inf % m.info.width) +
                     " (ROS order); use NaN for no data");
  if (finite == 0) throw InputError("elevation holds no finite value (all NaN)");
  return g;
}

Terrain terrainFromMsg(const lava_forecast::TerrainMap& m) { return Terrain(elevationFromMsg(m)); }

IncomingMap incomingMapFromMsg(const lava_forecast::TerrainMap& m) {
  IncomingMap in;
  in.grid = elevationFromMsg(m);
  in.vertical_datum = m.vertical_datum;
  in.replace = m.replace;
  return in;
}

lava_forecast::TerrainMap terrainToMsg(const Terrain& t, const std::string& frame, const ros::Time& stamp,
                                       const MapFrame& map) {
  lava_forecast::TerrainMap m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.info = infoFromGeometry(map.localGeometry(t.geometry()), stamp);
  m.elevation = toRosOrder(t.elevation());
  m.crs = t.geometry().crs;
  return m;
}

VentObservation ventFromMsg(const lava_forecast::VentObservation& m, const tf2::Transform& to_crs, double time,
                            const CrsTransform* from_wgs84) {
  if (m.active && std::isnan(m.temperature))
    throw InputError("temperature must be finite and positive [K], or 0 when not observed (got nan)");
  VentObservation v;
  if (m.geographic) {
    if (!(m.latitude >= -90.0 && m.latitude <= 90.0) || !(m.longitude >= -180.0 && m.longitude <= 180.0))
      throw InputError("latitude " + numberText(m.latitude) + ", longitude " + numberText(m.longitude) +
                       " [deg] is off the globe (latitude in [-90, 90], longitude in [-180, 180])");
    if (!from_wgs84)
      throw InputError("the position is a latitude/longitude but the DEM names no CRS to place it in: send it in "
                       "map coordinates (geographic false)");
    v.vent.lonlat = {m.longitude, m.latitude};
    v.vent.position = from_wgs84->apply(v.vent.lonlat);
  } else {
    const tf2::Vector3 p = to_crs * tf2::Vector3(m.position.x, m.position.y, m.position.z);
    v.vent.position = {p.x(), p.y()};
  }
  v.time = time;
  v.vent.id = m.vent_id;
  v.vent.rate = RateSchedule::constant(m.effusion_rate);
  v.vent.rate_stddev = m.effusion_rate_stddev;
  if (m.temperature != 0.0) v.vent.temperature = m.temperature;
  v.active = m.active;
  return v;
}

namespace {
/// Where one coordinate of a point lies in its bytes, and how to read it.
struct CoordField {
  std::uint32_t offset = 0;
  bool f64 = false;
};

CoordField coordField(const sensor_msgs::PointCloud2& m, const char* name) {
  using sensor_msgs::PointField;
  const auto it = std::find_if(m.fields.begin(), m.fields.end(), [&](const PointField& f) { return f.name == name; });
  if (it == m.fields.end()) {
    std::string have;
    for (const PointField& f : m.fields) have += (have.empty() ? "" : ", ") + f.name;
    throw InputError(std::string("the point cloud has no field '") + name + "' (its fields: " +
                     (have.empty() ? "none" : have) + "): it needs x, y and z");
  }
  if (it->datatype != PointField::FLOAT32 && it->datatype != PointField::FLOAT64)
    throw InputError(std::string("the point cloud's field '") + name + "' is of datatype " +
                     std::to_string(it->datatype) + ": x, y and z must be FLOAT32 (7) or FLOAT64 (8)");
  if (it->count > 1)
    throw InputError(std::string("the point cloud's field '") + name + "' holds " + std::to_string(it->count) +
                     " values a point: x, y and z must hold one each");
  CoordField c;
  c.offset = it->offset;
  c.f64 = it->datatype == PointField::FLOAT64;
  if (static_cast<std::uint64_t>(c.offset) + (c.f64 ? 8 : 4) > m.point_step)
    throw InputError(std::string("the point cloud's field '") + name + "' at offset " + std::to_string(c.offset) +
                     " overruns its point_step of " + std::to_string(m.point_step) + " bytes");
  return c;
}

bool hostIsBigEndian() {
  const std::uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 0;
}

double readCoord(const std::uint8_t* p, const CoordField& f, bool swap) {
  unsigned char b[8];
  const std::size_t n = f.f64 ? 8 : 4;
  std::memcpy(b, p + f.offset, n);
  if (swap) std::reverse(b, b + n);
  if (f.f64) {
    double d;
    std::memcpy(&d, b, 8);
    return d;
  }
  float v;
  std::memcpy(&v, b, 4);
  return v;
}
}  // namespace

std::vector<CloudPoint> cloudPointsFromMsg(const sensor_msgs::PointCloud2& m, const tf2::Transform& to_crs) {
  const std::uint64_t n = static_cast<std::uint64_t>(m.width) * m.height;
  if (n == 0) return {};
  const CoordField fx = coordField(m, "x"), fy = coordField(m, "y"), fz = coordField(m, "z");
  if (static_cast<std::uint64_t>(m.width) * m.point_step > m.row_step)
    throw InputError("the point cloud's row_step (" + std::to_string(m.row_step) + " bytes) is less than width * "
                     "point_step = " + std::to_string(m.width) + " * " + std::to_string(m.point_step));
  const std::uint64_t need = static_cast<std::uint64_t>(m.height - 1) * m.row_step +
                             static_cast<std::uint64_t>(m.width) * m.point_step;
  if (m.data.size() < need)
    throw InputError("the point cloud's data holds " + std::to_string(m.data.size()) + " bytes, " +
                     std::to_string(m.height) + " rows of " + std::to_string(m.width) + " points need " +
                     std::to_string(need) + " (row_step " + std::to_string(m.row_step) + ", point_step " +
                     std::to_string(m.point_step) + ")");
  const bool swap = static_cast<bool>(m.is_bigendian) != hostIsBigEndian();
  std::vector<CloudPoint> out;
  out.reserve(n);
  for (std::uint32_t r = 0; r < m.height; ++r) {
    const std::uint8_t* row = m.data.data() + static_cast<std::size_t>(r) * m.row_step;
    for (std::uint32_t c = 0; c < m.width; ++c) {
      const std::uint8_t* p = row + static_cast<std::size_t>(c) * m.point_step;
      const tf2::Vector3 v =
          to_crs * tf2::Vector3(readCoord(p, fx, swap), readCoord(p, fy, swap), readCoord(p, fz, swap));
      out.push_back({v.x(), v.y(), v.z()});
    }
  }
  return out;
}

lava_forecast::FlowForecast forecastToMsg(const ForecastFields& f, const ForecastSummary& s, double threshold,
                                          const MapFrame& map, const EnsembleResult* ensemble) {
  lava_forecast::FlowForecast m;
  m.info = infoFromGeometry(map.localGeometry(f.thickness.geo));
  m.thickness = toRosOrder(f.thickness);
  m.max_thickness = toRosOrder(f.max_thickness);
  m.arrival_time = toRosOrder(f.arrival_time);
  if (f.surface_temperature.geo.size() > 0) m.surface_temperature = toRosOrder(f.surface_temperature);
  if (ensemble && !ensemble->draws.empty()) {
    const EnsembleFields& e = ensemble->fields;
    m.inundation_probability = toRosOrder(e.inundation_probability);
    m.arrival_time_p10 = toRosOrder(e.arrival_p10);
    m.arrival_time_p50 = toRosOrder(e.arrival_p50);
    m.arrival_time_p90 = toRosOrder(e.arrival_p90);
    m.thickness_mean = toRosOrder(e.thickness_mean);
    m.thickness_p90 = toRosOrder(e.thickness_p90);
    m.ensemble_members = static_cast<uint32_t>(ensemble->draws.size());
    m.ensemble_seed = ensemble->seed;
  } else {
    m.inundation_probability.resize(m.max_thickness.size());
    const float thr = static_cast<float>(threshold);
    for (std::size_t i = 0; i < m.max_thickness.size(); ++i) {
      const float h = m.max_thickness[i];
      m.inundation_probability[i] = std::isnan(h) ? std::numeric_limits<float>::quiet_NaN() : (h >= thr ? 1.0f : 0.0f);
    }
  }
  m.erupted_volume = s.budget.erupted;
  m.resident_volume = s.budget.resident;
  m.outflow_volume = s.budget.outflow;
  m.solidified_volume = s.budget.solidified;
  if (f.solidified_thickness.geo.size() > 0) m.solidified_thickness = toRosOrder(f.solidified_thickness);
  m.particles = static_cast<uint32_t>(s.particles);
  m.arrival_threshold = threshold;
  m.particle_spacing = s.numerics.spacing;
  m.expected_error = expectedThicknessError(s.numerics.spacing, std::min(f.thickness.geo.dx, f.thickness.geo.dy));
  m.wall_time = s.wall_time;
  m.speedup = s.wall_time > 0 ? s.sim_time / s.wall_time : 0.0;
  return m;
}

namespace {
/// -1 where `g` is NaN (no data), value(cell) elsewhere, in ROS row order.
template <class F>
nav_msgs::OccupancyGrid occupancy(const Grid<float>& g, const std::string& frame, const ros::Time& stamp,
                                  const MapFrame& map, F value) {
  nav_msgs::OccupancyGrid o;
  o.header.frame_id = frame;
  o.header.stamp = stamp;
  o.info = infoFromGeometry(map.localGeometry(g.geo), stamp);
  const std::vector<float> v = toRosOrder(g);
  o.data.resize(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) o.data[i] = std::isnan(v[i]) ? -1 : static_cast<std::int8_t>(value(v[i]));
  return o;
}
}  // namespace

nav_msgs::OccupancyGrid occupancyFromThickness(const Grid<float>& thickness, double threshold,
                                               const std::string& frame, const ros::Time& stamp, const MapFrame& map) {
  return occupancy(thickness, frame, stamp, map, [&](float h) { return h >= threshold ? 100 : 0; });
}

nav_msgs::OccupancyGrid occupancyFromProbability(const Grid<float>& probability, const std::string& frame,
                                                 const ros::Time& stamp, const MapFrame& map) {
  return occupancy(probability, frame, stamp, map,
                   [](float p) { return std::lround(100.0f * std::clamp(p, 0.0f, 1.0f)); });
}

}  // namespace lava::rosconv
