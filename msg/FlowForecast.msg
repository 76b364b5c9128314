# A lava-flow forecast on the terrain grid. Published latched: a late subscriber gets the newest forecast.
# header.stamp: forecast start (the nowcast time it was forked at), the stamp of every output of this forecast
# (the inundation grid, the markers, the particle cloud); header.frame_id: the node's map_frame.
std_msgs/Header header
# Grid of every layer below (same layout as TerrainMap: row-major from the lower-left origin).
nav_msgs/MapMetaData info
# Forecast span [s]: the layers describe [header.stamp, header.stamp + horizon].
float64 horizon
# Lava thickness at header.stamp + horizon [m]; NaN on no-data cells.
float32[] thickness
# Largest thickness over the span [m]; NaN on no-data cells.
float32[] max_thickness
# First time the thickness exceeded the arrival threshold [s since header.stamp]; NaN where never.
float32[] arrival_time
# Probability that the cell is inundated (thickness >= threshold) within the span [0..1]; NaN on no data.
# The share of the ensemble's members whose max thickness reached the threshold (~ensemble/members > 0); without
# an ensemble, the deterministic run's 0 or 1.
float32[] inundation_probability
# Ensemble forecasts only (empty otherwise): arrival time percentiles [s since header.stamp] over the members,
# nearest rank, NaN where fewer than that share of members arrived; thickness at header.stamp + horizon [m], mean
# and 90th percentile over the members. Every other layer is the deterministic (unperturbed) run's.
float32[] arrival_time_p10
float32[] arrival_time_p50
float32[] arrival_time_p90
float32[] thickness_mean
float32[] thickness_p90
# Members of the ensemble (0: none) and its seed (member k's perturbation is fixed by seed and k).
uint32 ensemble_members
uint64 ensemble_seed
# Thermal forecasts: radiating surface temperature of the lava at header.stamp + horizon [K], NaN where there is no
# lava; empty when the node runs isothermal lava.
float32[] surface_temperature
# Thermal forecasts: thickness of the lava that solidified onto the terrain by header.stamp + horizon [m] (the bed
# later lava flows over); NaN on no-data cells; empty when the node runs isothermal lava.
float32[] solidified_thickness
# Volume budget at header.stamp + horizon, cumulative since the eruption began [m3]:
# erupted_volume = resident_volume + outflow_volume + solidified_volume (0 unless thermal).
float64 erupted_volume
float64 resident_volume
float64 outflow_volume
float64 solidified_volume
# Particles at the end of the forecast.
uint32 particles
# The vents the forecast ran with, one entry per vent in all four arrays: id, position in header.frame_id [m] (z: the
# terrain's elevation there), effusion rate [m3/s] and its one-sigma uncertainty [m3/s] (the ensemble's spread).
string[] vent_ids
geometry_msgs/Point[] vent_positions
float64[] vent_rates
float64[] vent_rate_stddevs
# Thickness that counts as inundated [m] (arrival_time, inundation_probability).
float64 arrival_threshold
# Particle spacing the forecast ran at [m] (~solver/wall_budget chooses it), and the L1 thickness error expected
# at that spacing against the converged forecast [-] (docs/benchmarks/terrain_accuracy.md, "Error model").
float64 particle_spacing
float64 expected_error
# Wall-clock time the forecast took [s], and horizon / wall_time [-].
float64 wall_time
float64 speedup
