#include "forecast_markers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "lava_forecast/core/colour_map.hpp"
#include "lava_forecast/core/contours.hpp"
#include "lava_forecast/core/raster_mesh.hpp"
#include "lava_forecast/formats/utc_time.hpp"

namespace lava {
namespace rosviz {

namespace {

using visualization_msgs::Marker;
using visualization_msgs::MarkerArray;

constexpr double kLift = 2.0;  // [m] lines above the surface, so the mesh does not hide them
// Labels of vents and isochrones move this share of the way towards the view's camera (Overlay::towardsCamera):
// the lava's steep edges and the slopes around a vent would hide them where they are.
constexpr double kLabelPull = 0.25;

std_msgs::ColorRGBA rgba(double r, double g, double b, double a = 1.0) {
  std_msgs::ColorRGBA c;
  c.r = static_cast<float>(r);
  c.g = static_cast<float>(g);
  c.b = static_cast<float>(b);
  c.a = static_cast<float>(a);
  return c;
}
std_msgs::ColorRGBA rgba(const Rgb& c) { return rgba(c.r / 255.0, c.g / 255.0, c.b / 255.0); }

geometry_msgs::Point point(double x, double y, double z) {
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

Marker base(const std::string& frame, const ros::Time& stamp, const std::string& ns, int id, int type) {
  Marker m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  m.color = rgba(1, 1, 1);
  return m;
}

Marker text(const std::string& frame, const ros::Time& stamp, const std::string& ns, int id, double x, double y,
            double z, double height, const std::string& s) {
  Marker m = base(frame, stamp, ns, id, Marker::TEXT_VIEW_FACING);
  m.pose.position = point(x, y, z);
  m.scale.x = m.scale.y = 0.0;
  m.scale.z = height;
  m.text = s;
  return m;
}

Marker deleteAll() {
  Marker m;
  m.action = Marker::DELETEALL;
  return m;
}

/// Triangles as rviz wants them: three points per triangle, a colour per point.
template <class Colour>
Marker meshMarker(const TriangleMesh& mesh, Marker m, Colour&& colour) {
  m.points.reserve(mesh.triangles.size());
  m.colors.reserve(mesh.triangles.size());
  for (std::uint32_t k : mesh.triangles) {
    const TriangleMesh::Vertex& v = mesh.vertices[k];
    m.points.push_back(point(v.x, v.y, v.z));
    m.colors.push_back(colour(v.value));
  }
  return m;
}

/// Elevation of the displayed surface (bed + thickness) at (x, y), for lines and labels.
double surfaceAt(const Terrain& t, const Grid<float>& h, double x, double y) {
  if (!t.valid(x, y)) return t.maxElevation();
  const RasterGeometry& g = h.geo;
  const int c = std::clamp(g.colOf(x), 0, g.cols - 1), r = std::clamp(g.rowOf(y), 0, g.rows - 1);
  const double hv = h.at(c, r);
  return t.height(x, y) + (std::isfinite(hv) ? hv : 0.0);
}

/// Where view-facing markers go so that `view`, looking at `focus`, shows them at screen position (sx, sy), in
/// units of half the screen's height from its centre, x to the right, y up: on a plane perpendicular to the view
/// at kDepth of the way from the camera to the focus, in front of the terrain around the focus.
class Overlay {
 public:
  static constexpr double kDepth = 0.6;

  Overlay(const ViewPose& view, const geometry_msgs::Point& focus) {
    const double cy = std::cos(view.yaw), sy = std::sin(view.yaw), cp = std::cos(view.pitch), sp = std::sin(view.pitch);
    camera_ = point(focus.x + view.distance * cy * cp, focus.y + view.distance * sy * cp, focus.z + view.distance * sp);
    o_ = towardsCamera(focus, 1 - kDepth);
    r_ = point(-sy, cy, 0);             // screen right: horizontal
    u_ = point(-cy * sp, -sy * sp, cp);  // screen up
    scale_ = kDepth * view.distance * std::tan(0.5 * view.fov);
  }
  /// Half the screen's height on that plane [m]: sizes are fractions of it.
  double scale() const { return scale_; }
  /// `p` [m] moved `fraction` of the way towards the camera: the same place on the screen, in front of what is
  /// near it (rviz's text is depth-tested). Text there needs (1 - fraction) of its height to look as large.
  geometry_msgs::Point towardsCamera(const geometry_msgs::Point& p, double fraction) const {
    return point(p.x + fraction * (camera_.x - p.x), p.y + fraction * (camera_.y - p.y),
                 p.z + fraction * (camera_.z - p.z));
  }
  geometry_msgs::Point at(double sx, double sy) const {
    const double a = sx * scale_, b = sy * scale_;
    return point(o_.x + a * r_.x + b * u_.x, o_.y + a * r_.y + b * u_.y, o_.z + a * r_.z + b * u_.z);
  }

 private:
  geometry_msgs::Point camera_, o_, r_, u_;
  double scale_;
};

/// Isolines of `grid` at `level` as one LINE_LIST (segment pairs) draped over the lava surface; the label goes at
/// the middle of the longest line.
void addIsoline(MarkerArray& out, const ForecastView& v, const Overlay& o, const Grid<float>& grid, double level,
                const Grid<float>& h, const std::string& ns, int id, double width, const std_msgs::ColorRGBA& colour,
                const std::string& label) {
  const std::vector<Polyline> lines = isolines(grid, level);
  if (lines.empty()) return;
  Marker m = base(v.frame, v.stamp, ns, id, Marker::LINE_LIST);
  m.scale.x = width;
  m.color = colour;
  for (const Polyline& l : lines) {
    for (std::size_t k = 1; k < l.points.size(); ++k)
      for (const Vec2& p : {l.points[k - 1], l.points[k]})
        m.points.push_back(point(p.x, p.y, surfaceAt(*v.terrain, h, p.x, p.y) + kLift));
  }
  out.markers.push_back(m);
  if (label.empty()) return;
  const Vec2 p = labelPoint(lines);
  const geometry_msgs::Point q =
      o.towardsCamera(point(p.x, p.y, surfaceAt(*v.terrain, h, p.x, p.y) + 4 * width), kLabelPull);
  out.markers.push_back(text(v.frame, v.stamp, ns + "_labels", id, q.x, q.y, q.z, 3 * width * (1 - kLabelPull), label));
}

/// The inundated cells (max thickness >= threshold): their count, centroid, mean surface elevation and extent.
struct Footprint {
  std::size_t cells = 0;
  double x = 0, y = 0, z = 0;       ///< centroid [m] and mean surface elevation [m]
  double extent = 0;                ///< larger side of the bounding box of their centres [m]
};

Footprint footprint(const ForecastView& v) {
  const Grid<float>& hm = v.fields->max_thickness;
  const Grid<float>& h = v.fields->thickness;
  const Grid<double>& bed = v.terrain->elevation();
  const RasterGeometry& g = hm.geo;
  Footprint f;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const float m = hm.at(c, r);
      if (!(m >= v.threshold) || !std::isfinite(bed.at(c, r))) continue;
      const double x = g.cellCentreX(c), y = g.cellCentreY(r), hv = h.at(c, r);
      ++f.cells;
      f.x += x, f.y += y, f.z += bed.at(c, r) + (std::isfinite(hv) ? hv : 0.0);
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  if (f.cells == 0) return f;
  f.x /= f.cells, f.y /= f.cells, f.z /= f.cells;
  f.extent = std::max(x1 - x0, y1 - y0);
  return f;
}

geometry_msgs::Point focusOf(const ForecastView& v, const Footprint& fp) {
  const Terrain& t = *v.terrain;
  const RasterGeometry& g = t.geometry();
  double x = 0.5 * (g.x_min + g.xMax()), y = 0.5 * (g.yMin() + g.y_max), z = NAN;
  if (fp.cells > 0) {
    x = fp.x, y = fp.y, z = fp.z;
  } else if (!v.vents.empty()) {
    x = y = 0;
    for (const VentLabel& vent : v.vents) x += vent.position.x, y += vent.position.y;
    x /= v.vents.size(), y /= v.vents.size();
  }
  if (!std::isfinite(z)) z = t.valid(x, y) ? t.height(x, y) : 0.5 * (t.minElevation() + t.maxElevation());
  return point(x, y, z);
}

/// The title at the top of the view's screen and the legend at its right: view-facing text and swatches that
/// are quads on the Overlay's plane, square on the screen.
void addOverlay(MarkerArray& out, const ForecastView& v, const Overlay& o, const Footprint& fp, double h_top,
                bool lava) {
  auto label = [&](const std::string& ns, int id, double sx, double sy, double height, const std::string& s) {
    const geometry_msgs::Point p = o.at(sx, sy);
    out.markers.push_back(text(v.frame, v.stamp, ns, id, p.x, p.y, p.z, height * o.scale(), s));
  };
  char buf[96];
  label("title", 0, 0.0, 0.86, 0.075,
        v.has_forecast ? forecastTimeText(v.stamp.toSec(), v.horizon)
                       : "no forecast yet (" + displayUtc(v.stamp.toSec()) + ")");
  if (v.has_forecast) {
    const RasterGeometry& g = v.fields->max_thickness.geo;
    if (fp.cells > 0)
      std::snprintf(buf, sizeof buf, "inundated %.3g km2 (lava >= %g m)", fp.cells * g.dx * g.dy * 1e-6, v.threshold);
    else
      std::snprintf(buf, sizeof buf, "no lava");
    label("title", 1, 0.0, 0.76, 0.05, buf);
  }
  if (!lava) return;

  // Legend: kClasses swatches from 0 (bottom) to h_top, each labelled with its range, under a heading.
  constexpr int kClasses = 5;
  constexpr double kX = 1.0, kY = -0.25, kPitch = 0.12, kSwatch = 0.09, kText = 0.06;  // screen units
  Marker swatches = base(v.frame, v.stamp, "legend", 0, Marker::TRIANGLE_LIST);
  for (int k = 0; k < kClasses; ++k) {
    const double x0 = kX - 0.5 * kSwatch, x1 = kX + 0.5 * kSwatch;
    const double y0 = kY + kPitch * k - 0.5 * kSwatch, y1 = y0 + kSwatch;
    const std_msgs::ColorRGBA c = rgba(thicknessColour(h_top * (k + 0.5) / kClasses, h_top));
    for (const auto& p : {o.at(x0, y0), o.at(x1, y0), o.at(x1, y1), o.at(x0, y0), o.at(x1, y1), o.at(x0, y1)}) {
      swatches.points.push_back(p);
      swatches.colors.push_back(c);
    }
  }
  out.markers.push_back(swatches);
  // View-facing text is centred on its position: each label moves right by half its width (about 0.55 text
  // heights a character) beyond its swatch.
  auto rightOf = [&](int id, double sy, const std::string& s) {
    label("legend", id, kX + 0.5 * kSwatch + 0.3 * kText + 0.5 * 0.55 * kText * s.size(), sy, kText, s);
  };
  for (int k = 0; k < kClasses; ++k) {
    std::snprintf(buf, sizeof buf, "%g-%g m", h_top * k / kClasses, h_top * (k + 1) / kClasses);
    rightOf(1 + k, kY + kPitch * k, buf);
  }
  label("legend", 1 + kClasses, kX + 0.12, kY + kPitch * kClasses, kText, "lava thickness");
}

/// Every marker's points (lists) or position (single shapes) moved into the map frame.
MarkerArray inMapFrame(MarkerArray a, const MapFrame& map) {
  for (Marker& m : a.markers) {
    if (m.action == Marker::DELETEALL) continue;
    if (m.points.empty()) {
      m.pose.position.x -= map.origin.x;
      m.pose.position.y -= map.origin.y;
    }
    for (geometry_msgs::Point& p : m.points) {
      p.x -= map.origin.x;
      p.y -= map.origin.y;
    }
  }
  return a;
}

}  // namespace

geometry_msgs::Point flowFocus(const ForecastView& v) { return focusOf(v, footprint(v)); }

geometry_msgs::TransformStamped flowFrame(const ForecastView& v, const std::string& child) {
  const geometry_msgs::Point p = flowFocus(v);
  const Vec2 local = v.map.toLocal({p.x, p.y});  // the focus is in the DEM's CRS, like every marker before inMapFrame
  geometry_msgs::TransformStamped tf;
  tf.header.frame_id = v.frame;
  tf.header.stamp = v.stamp;
  tf.child_frame_id = child;
  tf.transform.translation.x = local.x;
  tf.transform.translation.y = local.y;
  tf.transform.translation.z = p.z;
  tf.transform.rotation.w = 1.0;
  return tf;
}

MarkerArray terrainMarkers(const Terrain& t, const std::string& frame, const ros::Time& stamp, const MapFrame& map,
                           std::size_t max_vertices) {
  MarkerArray out;
  out.markers.push_back(deleteAll());
  const TriangleMesh mesh = terrainMesh(t, max_vertices);
  Marker m = base(frame, stamp, "terrain", 0, Marker::TRIANGLE_LIST);
  out.markers.push_back(meshMarker(mesh, m, [](double shade) {
    const double g = 0.12 + 0.75 * (std::isfinite(shade) ? shade : 0.5);
    return rgba(g, g, 0.97 * g);
  }));
  return inMapFrame(std::move(out), map);
}

MarkerArray forecastMarkers(const ForecastView& v) {
  MarkerArray out;
  out.markers.push_back(deleteAll());
  const Terrain& t = *v.terrain;
  const ForecastFields& f = *v.fields;
  const double dx = t.geometry().dx;

  const double h_top = thicknessScaleTop(f.thickness);
  const TriangleMesh lava = lavaSurfaceMesh(t, f.thickness, v.threshold, kLavaVertices);
  if (lava.triangleCount() > 0)
    out.markers.push_back(meshMarker(lava, base(v.frame, v.stamp, "lava_surface", 0, Marker::TRIANGLE_LIST),
                                     [h_top](double h) { return rgba(thicknessColour(h, h_top)); }));
  const Footprint fp = footprint(v);
  const Overlay o(v.view, focusOf(v, fp));
  addOverlay(out, v, o, fp, h_top, lava.triangleCount() > 0);

  // Each vent: a sphere on the lava surface and a leader line up to its label ("id: rate m3/s") 5 cells above it.
  int id = 0;
  Marker leaders = base(v.frame, v.stamp, "vents", static_cast<int>(v.vents.size()), Marker::LINE_LIST);
  leaders.scale.x = 0.15 * dx;
  for (const VentLabel& vent : v.vents) {
    const double x = vent.position.x, y = vent.position.y;
    const double z = t.valid(x, y) ? surfaceAt(t, f.thickness, x, y) : t.maxElevation();
    Marker s = base(v.frame, v.stamp, "vents", id, Marker::SPHERE);
    s.pose.position = point(x, y, z + kLift);
    s.scale.x = s.scale.y = s.scale.z = 3.0 * dx;
    s.color = rgba(1.0, 0.25, 0.0);
    out.markers.push_back(s);
    const geometry_msgs::Point top = o.towardsCamera(point(x, y, z + 4 * dx), kLabelPull);
    const geometry_msgs::Point at = o.towardsCamera(point(x, y, z + 5 * dx), kLabelPull);
    leaders.points.push_back(point(x, y, z + kLift));
    leaders.points.push_back(top);
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s: %g m3/s", vent.id.c_str(), vent.rate);
    out.markers.push_back(text(v.frame, v.stamp, "vent_labels", id, at.x, at.y, at.z, 2.5 * dx * (1 - kLabelPull), buf));
    ++id;
  }
  if (!leaders.points.empty()) out.markers.push_back(leaders);

  id = 0;
  for (double level : roundLevels(v.horizon, kMaxIsochrones))
    addIsoline(out, v, o, f.arrival_time, level, f.thickness, "isochrones", id++, 0.5 * dx, rgba(0.35, 0.9, 1.0),
               isochroneLabel(level));
  // The front at the horizon: where the thickness crosses the inundation threshold.
  addIsoline(out, v, o, f.thickness, v.threshold, f.thickness, "front", 0, 0.5 * dx, rgba(1.0, 1.0, 0.3), "");
  return inMapFrame(std::move(out), v.map);
}

}  // namespace rosviz
}  // namespace lava
