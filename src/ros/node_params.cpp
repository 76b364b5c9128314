#include "node_params.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <yaml-cpp/yaml.h>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/scene_yaml.hpp"

namespace lava::rosnode {

namespace {

using XmlRpc::XmlRpcValue;

/// The node's own parameters: a string or a number each.
struct NodeOnly {
  const char* name;
  std::string NodeParams::*text;
  double NodeParams::*number;
};
const NodeOnly kNodeOnly[] = {
    {"dem_file", &NodeParams::dem_file, nullptr},
    {"map_frame", &NodeParams::map_frame, nullptr},
    {"crs_frame", &NodeParams::crs_frame, nullptr},
    {"output_dir", &NodeParams::output_dir, nullptr},
    {"output_keep", nullptr, &NodeParams::output_keep},
    {"horizon", nullptr, &NodeParams::horizon},
    {"forecast_period", nullptr, &NodeParams::forecast_period},
    {"max_future_stamp", nullptr, &NodeParams::max_future_stamp},
    {"max_past_stamp", nullptr, &NodeParams::max_past_stamp},
    {"max_vent_rate", nullptr, &NodeParams::max_vent_rate},
    {"max_terrain_rate", nullptr, &NodeParams::max_terrain_rate},
    {"checkpoint_file", &NodeParams::checkpoint_file, nullptr},
    {"checkpoint_interval", nullptr, &NodeParams::checkpoint_interval},
    {"diagnostic_period", nullptr, nullptr},  // diagnostic_updater's own
};

/// A number parameter: an int or a double.
double number(const XmlRpcValue& value, const std::string& name, const char* unit) {
  if (value.getType() == XmlRpcValue::TypeInt) return static_cast<int>(value);
  if (value.getType() == XmlRpcValue::TypeDouble) return static_cast<double>(value);
  throw InputError(name + " must be a number " + unit);
}

/// ~terrain/*: how incoming maps and clouds are brought onto the DEM.
void readTerrain(const XmlRpcValue& v, NodeParams& out) {
  if (v.getType() != XmlRpcValue::TypeStruct)
    throw InputError("~terrain must be a group of parameters (assume_dem_crs, vertical_datum, vertical_offset, "
                     "cloud_min_points, grid_map_layer, tf_wait)");
  TerrainCrsOptions& t = out.terrain;
  for (const auto& [key, value] : v) {
    const std::string name = "~terrain/" + key;
    if (key == "assume_dem_crs") {
      if (value.getType() != XmlRpcValue::TypeBoolean) throw InputError(name + " must be true or false");
      t.assume_dem_crs = static_cast<bool>(value);
    } else if (key == "vertical_datum") {
      if (value.getType() != XmlRpcValue::TypeString) throw InputError(name + " must be a string");
      t.vertical_datum = static_cast<std::string>(value);
    } else if (key == "vertical_offset") {
      const double d = number(value, name, "[m]");
      if (!std::isfinite(d)) throw InputError(name + " must be finite [m] (leave it unset for none)");
      t.vertical_offset = d;
    } else if (key == "cloud_min_points") {
      if (value.getType() != XmlRpcValue::TypeInt || static_cast<int>(value) < 1)
        throw InputError(name + " must be a whole number >= 1 (points a cell needs)");
      out.cloud.min_points = static_cast<int>(value);
    } else if (key == "grid_map_layer") {
      if (value.getType() != XmlRpcValue::TypeString || static_cast<std::string>(value).empty())
        throw InputError(name + " must be a layer name");
      out.grid_map_layer = static_cast<std::string>(value);
    } else if (key == "tf_wait") {
      const double w = number(value, name, "[s]");
      if (!(std::isfinite(w) && w >= 0 && w <= 3600)) throw InputError(name + " must be in [0, 3600] [s]");
      out.tf_wait = w;
    } else {
      out.unknown.push_back(name);
    }
  }
}

/// ~what_if/*: forecasts of vents that are not observed.
void readWhatIf(const XmlRpcValue& v, NodeParams& out) {
  if (v.getType() != XmlRpcValue::TypeStruct)
    throw InputError("~what_if must be a group of parameters (clicked_point_rate)");
  for (const auto& [key, value] : v) {
    const std::string name = "~what_if/" + key;
    if (key == "clicked_point_rate") {
      const double q = number(value, name, "[m3/s]");
      if (!(std::isfinite(q) && q >= 0)) throw InputError(name + " must be >= 0 [m3/s] (0 = off)");
      out.what_if_rate = q;
    } else {
      out.unknown.push_back(name);
    }
  }
}

/// Names the live settings' server (cfg/Forecast.cfg) writes beside the node's parameters: a restart in the same
/// master finds them there. Their values at start are ~ensemble/members and ~solver/*, so these are ignored.
const char* const kLiveOnly[] = {"ensemble_members", "particle_spacing", "wall_budget"};

/// ~map_origin: [x, y] in the DEM's CRS [m].
void readMapOrigin(const XmlRpcValue& v, NodeParams& out) {
  const char* what = "~map_origin must be [x, y], two finite numbers in the DEM's CRS [m]";
  if (v.getType() != XmlRpcValue::TypeArray || v.size() != 2) throw InputError(what);
  double xy[2];
  for (int i = 0; i < 2; ++i) {
    const XmlRpcValue& e = v[i];
    if (e.getType() == XmlRpcValue::TypeInt) xy[i] = static_cast<int>(e);
    else if (e.getType() == XmlRpcValue::TypeDouble) xy[i] = static_cast<double>(e);
    else throw InputError(what);
    if (!std::isfinite(xy[i])) throw InputError(what);
  }
  out.map_origin = Vec2{xy[0], xy[1]};
}

/// Node parameters that are a key of a scene section: (node name, section, key).
const char* const kAliases[][3] = {
    {"backend", "solver", "backend"},
    {"arrival_threshold", "output", "arrival_threshold"},
    {"monitor_interval", "output", "monitor_interval"},
};

/// The scene sections the node reads under their own names.
const char* const kSections[] = {"lava", "thermal", "solver", "ensemble"};

/// The node's name of a scene path: 'solver.cfl' -> '~solver/cfl', 'output.arrival_threshold' -> '~arrival_threshold'.
std::string rosName(const std::string& path) {
  for (const auto& a : kAliases)
    if (path == std::string(a[1]) + "." + a[2]) return std::string("~") + a[0];
  std::string n = "~" + path;
  for (char& c : n)
    if (c == '.') c = '/';
  return n;
}

/// The parser's message with its quoted scene paths in the node's names.
std::string rosMessage(const std::string& what) {
  std::string out;
  std::size_t i = 0;
  while (i < what.size()) {
    const std::size_t a = what.find('\'', i);
    const std::size_t b = a == std::string::npos ? a : what.find('\'', a + 1);
    if (b == std::string::npos) break;
    const std::string inner = what.substr(a + 1, b - a - 1);
    bool path = inner.find(' ') == std::string::npos;
    if (path) {
      path = false;
      for (const char* s : {"lava", "thermal", "solver", "output", "ensemble"})
        path = path || inner == s || inner.rfind(std::string(s) + ".", 0) == 0;
    }
    out += what.substr(i, a - i) + "'" + (path ? rosName(inner) : inner) + "'";
    i = b + 1;
  }
  return out + what.substr(i);
}

std::string scalarText(const XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpcValue::TypeBoolean: return static_cast<bool>(v) ? "true" : "false";
    case XmlRpcValue::TypeInt: return std::to_string(static_cast<int>(v));
    case XmlRpcValue::TypeDouble: {
      const double d = v;
      if (std::isnan(d)) return ".nan";
      if (std::isinf(d)) return d > 0 ? ".inf" : "-.inf";
      return numberText(d, 17);  // reads back as the same double
    }
    case XmlRpcValue::TypeString: return static_cast<std::string>(v);
    default: return "";
  }
}

/// The same value as YAML: structs as mappings, arrays as sequences, scalars as their text.
YAML::Node toYaml(const XmlRpcValue& v) {
  YAML::Node n;
  if (v.getType() == XmlRpcValue::TypeStruct) {
    n = YAML::Node(YAML::NodeType::Map);
    for (const auto& kv : v) n[kv.first] = toYaml(kv.second);
  } else if (v.getType() == XmlRpcValue::TypeArray) {
    n = YAML::Node(YAML::NodeType::Sequence);
    for (int i = 0; i < v.size(); ++i) n.push_back(toYaml(v[i]));
  } else {
    n = scalarText(v);
  }
  return n;
}

bool has(const XmlRpcValue& tree, std::initializer_list<const char*> path) {
  const XmlRpcValue* v = &tree;
  for (const char* k : path) {
    if (v->getType() != XmlRpcValue::TypeStruct || !v->hasMember(k)) return false;
    v = &(*v)[k];
  }
  return true;
}

void readNodeOnly(const NodeOnly& p, const XmlRpcValue& v, NodeParams& out) {
  const std::string name = std::string("~") + p.name;
  if (p.text) {
    if (v.getType() != XmlRpcValue::TypeString) throw InputError(name + " must be a string");
    out.*p.text = static_cast<std::string>(v);
  } else if (p.number) {
    if (v.getType() == XmlRpcValue::TypeInt) out.*p.number = static_cast<int>(v);
    else if (v.getType() == XmlRpcValue::TypeDouble) out.*p.number = static_cast<double>(v);
    else throw InputError(name + " must be a number");
  }
}

}  // namespace

NodeParams nodeParams(const XmlRpcValue& tree_in, const std::string& source) {
  const XmlRpcValue tree = tree_in.getType() == XmlRpcValue::TypeStruct ? tree_in : XmlRpcValue();
  NodeParams p;
  YAML::Node sections(YAML::NodeType::Map);
  if (tree.valid()) {
    for (const auto& [key, value] : tree) {
      bool known = false;
      for (const NodeOnly& n : kNodeOnly)
        if (key == n.name) {
          readNodeOnly(n, value, p);
          known = true;
        }
      if (key == "terrain") {
        readTerrain(value, p);
        known = true;
      }
      if (key == "what_if") {
        readWhatIf(value, p);
        known = true;
      }
      if (key == "map_origin") {
        readMapOrigin(value, p);
        known = true;
      }
      for (const char* s : kSections)
        if (key == s) {
          sections[s] = toYaml(value);
          known = true;
        }
      for (const char* l : kLiveOnly) known = known || key == l;
      if (!known && std::none_of(std::begin(kAliases), std::end(kAliases), [&](const auto& a) { return key == a[0]; }))
        p.unknown.push_back("~" + key);
    }
    for (const auto& a : kAliases)  // after the sections: ~backend wins over ~solver/backend
      if (tree.hasMember(a[0])) sections[a[1]][a[2]] = toYaml(tree[a[0]]);
  }
  // The node's thermal physics is off unless asked for; the scene's block turns it on by being there.
  if (sections["thermal"].IsMap() && !sections["thermal"]["enabled"]) sections["thermal"]["enabled"] = "false";

  std::vector<std::string> unknown;
  try {
    parseSceneOptions(sections, p.scene, source, &unknown);
  } catch (const InputError& e) {
    throw InputError(rosMessage(e.what()));
  }
  for (const std::string& u : unknown) p.unknown.push_back(rosName(u));

  Scene& s = p.scene;
  if (!has(tree, {"thermal", "viscosity", "mu0"})) s.thermal.viscosity.mu0 = s.lava.viscosity;
  if (!has(tree, {"thermal", "viscosity", "reference_temperature"}))
    s.thermal.viscosity.t_ref = s.thermal.eruption_temperature;
  // The forecast period is the natural deadline: each forecast should be ready before the next is due.
  if (!has(tree, {"solver", "wall_budget"}))
    s.solver.wall_budget = s.solver.particle_spacing > 0 ? 0.0 : p.forecast_period;
  if (p.map_frame.empty()) throw InputError("~map_frame must name a frame");
  if (p.crs_frame.empty() || p.crs_frame == p.map_frame)
    throw InputError("~crs_frame must name a frame other than ~map_frame ('" + p.map_frame + "')");
  if (!(std::isfinite(p.horizon) && p.horizon > 0)) throw InputError("~horizon must be positive [s]");
  if (!(std::isfinite(p.forecast_period) && p.forecast_period >= 0))
    throw InputError("~forecast_period must be >= 0 [s] (0 = off)");
  if (!(std::isfinite(p.max_future_stamp) && p.max_future_stamp >= 0))
    throw InputError("~max_future_stamp must be >= 0 [s]");
  if (!(std::isfinite(p.max_past_stamp) && p.max_past_stamp >= 0))
    throw InputError("~max_past_stamp must be >= 0 [s] (0 = no limit)");
  if (!(p.output_keep >= 0 && p.output_keep <= 1e6 && p.output_keep == std::floor(p.output_keep)))
    throw InputError("~output_keep must be a whole number >= 0 (0 = keep every forecast)");
  s.duration = p.horizon;
  validateScene(s);
  return p;
}

}  // namespace lava::rosnode
