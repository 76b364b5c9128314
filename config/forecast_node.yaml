# Private parameters of forecast_node (loaded by launch/forecast.launch; see docs/ros_node.md).
# dem_file: terrain loaded at start (any raster GDAL reads); empty = the bundled Mount St Helens 30 m DEM
#           (data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif in the package).
dem_file: ""
map_frame: map           # local frame of every output and of inputs sent in it: the DEM's CRS less map_origin
crs_frame: utm           # the DEM's CRS itself: tf2 parent of map_frame (crs_frame -> map_frame = map_origin), served by the node
# map_origin: [557955.0, 5108085.0]  # map_frame's origin in the DEM's CRS [m]; unset = the DEM's south-west corner
backend: auto            # auto | cpu | cuda (auto takes the GPU when one is usable)
horizon: 21600.0         # forecast span [s] (6 h)
forecast_period: 600.0   # a new forecast at least every this many seconds of ROS time [s]; 0 = only on changes
max_future_stamp: 5.0    # observations stamped later than now + this are rejected [s]
max_past_stamp: 3600.0   # inputs stamped earlier than now - this take effect now, with a warning (a bag played without --clock) [s]; 0 = no limit
max_vent_rate: 100.0     # vent observations a second (wall time, bursts of as many) beyond which a flood is dropped; <= 0 = no limit
max_terrain_rate: 10.0   # the same for terrain maps
terrain:                 # how incoming TerrainMaps are checked against the DEM (docs/ros_node.md, "Coordinate systems")
  assume_dem_crs: false  # true: a map with an empty crs is in the DEM's CRS; false: such a map is refused
  vertical_datum: ""     # the DEM's vertical datum (e.g. NGVD29); "" = unknown, maps' datums are not compared
  # vertical_offset: 0.0 # [m] added to a map in another vertical datum; unset: such a map is refused
  cloud_min_points: 3    # points of a terrain_cloud a DEM cell needs for their median to replace it
  grid_map_layer: elevation  # the elevation layer of a grid_map_msgs/GridMap on terrain_grid_map (builds with grid_map)
  tf_wait: 5.0           # wall seconds a TerrainMap waits for its frame's tf2 transform at its stamp before it is refused
what_if:                 # forecasts of vents nobody observed
  clicked_point_rate: 0.0  # [m3/s] of a what-if vent at each rviz /clicked_point (published on what_if/forecast); 0 = off
output_dir: ""           # archive each forecast's files in output_dir/<UTC start>/, output_dir/latest the newest ("" = no files)
output_keep: 48          # forecast folders kept in output_dir, the newest; 0 = all
checkpoint_file: ""      # the nowcast's checkpoint: restored at start when it exists, written on shutdown ("" = none)
checkpoint_interval: 300 # wall seconds between checkpoints; <= 0 = only on ~save_state and shutdown
arrival_threshold: 0.1   # thickness that counts as inundated [m] (arrival time, inundation grid)
monitor_interval: 0.0    # sampling of max thickness / arrival time [s]; 0 = horizon / 1000
lava:
  density: 2600.0        # [kg/m3]
  viscosity: 1000.0      # [Pa s]
thermal:                 # cooling lava (docs/method.md, "Rheology and cooling laws"); the scene's thermal block
  enabled: false         # false = isothermal lava at lava/viscosity: no temperature is carried or computed
  eruption_temperature: 1423.15  # [K] of vents whose observation gives none (VentObservation.temperature = 0)
  solidus: 1273.15       # lava at rest below this becomes terrain [K]; 0 = never
  stop_speed: 0.0001     # "at rest" [m/s]
  viscosity: {law: constant}  # constant (mu0 = lava/viscosity) | exponential (mu0, reference_temperature, b) | vft (A, B, C)
  yield: {law: none}     # none | constant (tau0 [Pa]) | dragoni (liquidus [K]) | magflow
  cooling: {emissivity: 0.95, ambient: 300.0, crust_fraction: 0.0, crust_temperature: 1273.15, convection: 10.0,
            ground_conductivity: 0.0, basal_layer: 1.0, heat_capacity: 1150.0}
ensemble:                # probabilistic forecasts (docs/method.md, "Ensembles"); members 0 = deterministic only
  members: 0             # runs per forecast, each perturbed; FlowForecast's inundation_probability is their share
  seed: 1                # member k's perturbation is fixed by (seed, k): the same seed, the same forecast
  threads: 0             # members at once on threads (0 = one per core); batched CUDA members all run together
  batch: true            # CUDA members step together as one solver (false: one solver and stream each)
  gpus: 0                # GPUs a batch is spread over, one block of members on each (0 = every usable GPU)
  batches_per_gpu: 0     # batches on each GPU, members dealt out by viscosity (0 = automatic: one per 50 members, up to 4)
  backend: auto          # auto (the forecast's) | cpu (CPU threads beside a GPU forecast: faster for small flows) | cuda
  vent_position_stddev: 0.0    # isotropic [m]
  viscosity_log10_stddev: 0.0  # [-], log-normal
  dem_noise: {amplitude: 0.0, correlation_length: 0.0}  # one-sigma [m], Gaussian correlation [m] (0 = per cell)
  # each vent's rate spread is its observation's effusion_rate_stddev [m3/s]
solver:
  velocity: green        # green (Kedadry & Cordonnier 2024) | local (lubrication, no horizontal viscosity)
  kernel: exact          # exact | series (K0/K1 approximation inside the Green kernel)
  particle_spacing: 0.0  # [m]; 0 = derived from the first eruption's rate and the DEM cell
  reference_thickness: 0.0  # [m]; 0 = derived
  cfl: 0.25
  diffusion_number: 0.2
  relaxation_floor: -1.0 # shortest relaxation time of a particle-scale wave [s]; -1 = auto (horizon x 1e-5), 0 = off
  implicit_gain: 40.0    # lava relaxing faster than this many floors steps semi-implicitly [-]; 1 = explicit
  implicit_sweeps: 16    # Jacobi sweeps of the semi-implicit surface per step [-]
  merge_ratio: 0.35      # particles stacked closer than this x the spacing merge in pairs [-]; 0 = off
  max_particles: 2000000
  threads: 0             # CPU threads; 0 = all cores
