// Scenes from YAML: the file format of the CLI (`lava_sim --scene`). Keep it stable; docs and users rely on it.
//
//   terrain: {file: dem.tif}             # relative paths are relative to the scene file
//   vents:
//     - {x: 562650.0, y: 5116370.0, rate: 50.0, start: 0.0, end: 21600.0}  # [m], [m3/s], [s]; optional id
//     - {x: ..., y: ..., rate: [[0, 10.0], [3600, 50.0]]}                  # schedule of [time s, rate m3/s]
//     - {lat: 46.2, lon: -122.19, rate: 5.0}                                 # WGS 84 [deg] instead of x, y
//   lava: {density: 2600.0, viscosity: 1000.0}                             # [kg/m3], [Pa s]; optional gravity
//   duration: 21600.0                                                      # [s]
//   solver: {backend: auto, velocity: green, kernel: exact, ...}           # every SolverOptions field, snake_case
//   output: {arrival_threshold: 0.1, monitor_interval: 0}                  # [m], [s]
//
// terrain.file, vents and duration are required; everything else has SolverOptions' / OutputOptions' defaults.
// A vent given by lat/lon comes back with Vent::lonlat set and no position: io/dem_crs.hpp's placeVents puts it on
// the DEM once the DEM is loaded.
// particle_spacing, reference_thickness, threads and monitor_interval also take `auto` (= 0).
#pragma once

#include <string>
#include <vector>

#include "lava_forecast/core/scene.hpp"

namespace YAML {
class Node;
}

namespace lava {

/// Parses and validates (validateScene) a scene file. The terrain path comes back absolute; it must exist.
/// Throws InputError naming the problem, the key's path (e.g. 'solver.cfl', 'vents[1].rate') and the file.
Scene loadScene(const std::string& path);

/// As loadScene, from YAML text: relative terrain paths are resolved against `base_dir` (the current
/// directory when empty), and messages say "in <source>".
Scene parseScene(const std::string& yaml_text, const std::string& base_dir, const std::string& source = "scene");

/// The option sections of a scene (lava, thermal, solver, output, ensemble; nothing else) from a YAML mapping,
/// onto `s`, with parseScene's keys, values and messages: what the ROS node reads from its parameters. A key no
/// section knows is refused as parseScene refuses it or, with `unknown`, listed there by its path
/// ('solver.cfll') and skipped. The scene is not validated (validateScene).
void parseSceneOptions(const YAML::Node& sections, Scene& s, const std::string& source,
                       std::vector<std::string>* unknown = nullptr);

}  // namespace lava
