#include "lava_forecast/formats/summary_json.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "lava_forecast/formats/sha256.hpp"
#include "lava_forecast/formats/utc_time.hpp"

namespace lava {
namespace {

/// Writes one "key": value line per call and takes care of the commas and indentation.
class JsonObject {
 public:
  JsonObject(std::string& out, int indent) : out_(out), indent_(indent) { out_ += "{\n"; }

  void number(const char* key, double v) {
    beginKey(key);
    out_ += numberText(v);  // shortest round-trip text, locale-independent
  }
  void integer(const char* key, unsigned long long v) {
    beginKey(key);
    out_ += std::to_string(v);
  }
  void string(const char* key, const std::string& v) {
    beginKey(key);
    appendString(v);
  }
  void boolean(const char* key, bool v) {
    beginKey(key);
    out_ += v ? "true" : "false";
  }
  /// An array of already formatted JSON values (numberText's, or strings in quotes).
  void array(const char* key, const std::vector<std::string>& values) {
    beginKey(key);
    out_ += '[';
    for (std::size_t i = 0; i < values.size(); ++i) out_ += (i ? ", " : "") + values[i];
    out_ += ']';
  }
  static std::string numberText(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[64];
    auto res = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, res.ptr);
  }
  /// Starts a nested object; write into it, then call its close().
  JsonObject object(const char* key) {
    beginKey(key);
    return JsonObject(out_, indent_ + 2);
  }
  /// Starts an array of objects: element() for each (then its close()), then endArray().
  void beginArray(const char* key) {
    beginKey(key);
    out_ += '[';
    first_element_ = true;
  }
  JsonObject element() {
    out_ += first_element_ ? "\n" : ",\n";
    first_element_ = false;
    out_.append(static_cast<std::size_t>(indent_ + 4), ' ');
    return JsonObject(out_, indent_ + 4);
  }
  void endArray() {
    if (!first_element_) {
      out_ += '\n';
      out_.append(static_cast<std::size_t>(indent_ + 2), ' ');
    }
    out_ += ']';
  }
  void close() {
    out_ += '\n';
    out_.append(static_cast<std::size_t>(indent_), ' ');
    out_ += '}';
  }

 private:
  void beginKey(const char* key) {
    if (!first_) out_ += ",\n";
    first_ = false;
    out_.append(static_cast<std::size_t>(indent_ + 2), ' ');
    appendString(key);
    out_ += ": ";
  }
  void appendString(const std::string& s) {
    out_ += '"';
    for (unsigned char c : s) {
      switch (c) {
        case '"': out_ += "\\\""; break;
        case '\\': out_ += "\\\\"; break;
        case '\n': out_ += "\\n"; break;
        case '\r': out_ += "\\r"; break;
        case '\t': out_ += "\\t"; break;
        default:
          if (c < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", c);
            out_ += buf;
          } else {
            out_ += static_cast<char>(c);
          }
      }
    }
    out_ += '"';
  }

  std::string& out_;
  int indent_;
  bool first_ = true;
  bool first_element_ = true;
};

void provenanceJson(JsonObject& o, const Provenance& p) {
  JsonObject pr = o.object("provenance");
  pr.string("package", "lava_forecast");
  pr.string("version", p.version);
  pr.string("forecast_start_utc", isoUtc(p.start_unix));
  pr.number("forecast_start_unix_s", p.start_unix);
  pr.number("horizon_s", p.horizon);
  pr.string("forecast_end_utc", isoUtc(p.start_unix + p.horizon));
  pr.string("arrival_time_reference", "seconds since " + isoUtc(p.start_unix));
  JsonObject dem = pr.object("dem");
  dem.string("file", p.dem_file);
  dem.string("file_sha256", p.dem_file_sha256);
  dem.string("terrain_sha256", p.terrain_sha256);
  dem.number("crs_epsg", p.dem_epsg > 0 ? p.dem_epsg : std::numeric_limits<double>::quiet_NaN());
  dem.string("crs_wkt", p.dem_crs_wkt);
  dem.integer("cols", static_cast<unsigned long long>(p.grid.cols));
  dem.integer("rows", static_cast<unsigned long long>(p.grid.rows));
  dem.number("cell_width_m", p.grid.dx);
  dem.number("cell_height_m", p.grid.dy);
  dem.number("x_min_m", p.grid.x_min);
  dem.number("y_max_m", p.grid.y_max);
  dem.close();
  pr.beginArray("vents");
  for (const Vent& v : p.vents) {
    JsonObject e = pr.element();
    e.string("id", v.id);
    e.number("x_m", v.position.x);
    e.number("y_m", v.position.y);
    e.number("rate_m3_s", v.rate.maxRate());
    e.number("rate_stddev_m3_s", v.rate_stddev);
    e.number("temperature_k", v.temperature);  // NaN (the scene's own) is null
    e.close();
  }
  pr.endArray();
  pr.close();
  JsonObject fp = o.object("footprint");
  fp.number("threshold_m", p.footprint.threshold);
  fp.number("flow_field_area_m2", p.footprint.flow_field);
  fp.number("molten_at_end_area_m2", p.footprint.molten);
  fp.number("solidified_area_m2", p.footprint.solidified);
  fp.close();
}

}  // namespace

std::string terrainSha256(const Grid<double>& elevation) {
  Sha256 h;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  unsigned char buf[8 * 4096];  // hashed a block at a time: one update per value is 8x slower
  std::size_t used = 0;
  for (double z : elevation.data) {
    const double v = std::isnan(z) ? nan : z;
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    for (int k = 0; k < 8; ++k) buf[used++] = static_cast<unsigned char>(bits >> (8 * k));
    if (used == sizeof buf) h.update(buf, used), used = 0;
  }
  h.update(buf, used);
  return h.hex();
}

std::string summaryJson(const ForecastSummary& s, const EnsembleResult* e, const ResolutionChoice* r,
                        const Provenance* provenance) {
  std::string out;
  JsonObject o(out, 0);
  o.number("erupted_volume_m3", s.budget.erupted);
  o.number("resident_volume_m3", s.budget.resident);
  o.number("outflow_volume_m3", s.budget.outflow);
  o.number("solidified_volume_m3", s.budget.solidified);
  o.number("volume_relative_error", s.budget.relativeError());
  o.integer("particles", s.particles);
  o.integer("steps", s.steps);
  o.number("start_time_s", s.start_time);
  o.number("sim_time_s", s.sim_time);
  o.number("wall_time_s", s.wall_time);
  o.number("speedup", s.sim_time / s.wall_time);  // wall time 0 gives inf or NaN, written as null
  o.number("inundated_area_m2", s.inundated_area);
  o.number("max_thickness_m", s.max_thickness);
  o.number("dt_min_s", s.dt_min);
  o.number("dt_max_s", s.dt_max);
  o.string("backend", s.backend);

  const Numerics& n = s.numerics;
  JsonObject num = o.object("numerics");
  num.number("particle_spacing_m", n.spacing);
  num.number("particle_volume_m3", n.particle_volume);
  num.number("support_radius_m", n.support);
  num.number("alpha", n.alpha);
  num.string("velocity", toString(n.velocity));
  num.string("kernel", toString(n.kernel));
  num.number("cfl", n.cfl);
  num.number("diffusion_number", n.diffusion_number);
  num.number("relaxation_floor_s", n.relaxation_floor);
  num.number("implicit_gain", n.implicit_gain);
  num.integer("implicit_sweeps", n.implicit_sweeps);
  num.number("merge_spacing_m", n.merge_spacing);
  num.number("kernel_extent", n.kernel_extent);
  num.number("max_green_radius_m", n.max_green_radius);
  num.number("min_thickness_m", n.min_thickness);
  num.integer("max_particles", n.max_particles);
  num.number("density_kg_m3", n.lava.density);
  num.number("viscosity_pa_s", n.lava.viscosity);
  num.number("gravity_m_s2", n.lava.gravity);
  num.close();
  if (e && !e->draws.empty()) {
    // Seeds as strings: a 64-bit seed does not survive a JSON reader's doubles.
    JsonObject en = o.object("ensemble");
    en.integer("members", e->draws.size());
    en.string("seed", std::to_string(e->seed));
    en.integer("threads", static_cast<unsigned long long>(e->threads));
    en.boolean("batched", e->batched);
    en.number("wall_time_s", e->wall_time);
    std::vector<std::string> seeds, viscosity, erupted;
    for (std::size_t k = 0; k < e->draws.size(); ++k) {
      seeds.push_back('"' + std::to_string(e->draws[k].seed) + '"');
      viscosity.push_back(JsonObject::numberText(e->draws[k].viscosity_factor));
      erupted.push_back(JsonObject::numberText(e->summaries[k].budget.erupted));
    }
    en.array("member_seeds", seeds);
    en.array("member_viscosity_factors", viscosity);
    en.array("member_erupted_volumes_m3", erupted);
    en.close();
  }
  if (r) {
    JsonObject res = o.object("resolution");
    res.number("wall_budget_s", r->budget);
    res.number("particle_spacing_m", r->spacing);
    res.number("dem_cell_m", r->dem_cell);
    res.number("predicted_wall_time_s", r->predicted_wall);
    res.number("probe_wall_time_s", r->probe_wall);
    res.number("cost_exponent", r->cost_exponent);
    res.number("expected_l1_thickness_error", r->expected_error);
    res.boolean("over_budget", r->over_budget);
    std::vector<std::string> spacing, wall, particles;
    for (const ResolutionProbe& p : r->probes) {
      spacing.push_back(JsonObject::numberText(p.spacing));
      wall.push_back(JsonObject::numberText(p.wall_time));
      particles.push_back(std::to_string(p.particles));
    }
    res.array("probe_spacings_m", spacing);
    res.array("probe_wall_times_s", wall);
    res.array("probe_particles", particles);
    res.close();
  }
  if (provenance) provenanceJson(o, *provenance);
  o.close();
  out += '\n';
  return out;
}

}  // namespace lava
