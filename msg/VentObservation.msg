# One observation of an eruptive vent. The latest accepted observation of a vent_id holds until the next one.
# header.stamp: time the observation refers to (the rate applies from then on); header.frame_id: frame of position
# (the node's local map_frame, also for an empty frame_id; its crs_frame, the DEM's CRS; or any frame tf2 knows).
std_msgs/Header header
# Identifies the vent across observations (non-empty).
string vent_id
# Vent position in header.frame_id; x, y are used, z is ignored (the vent sits on the terrain). Not used when
# `geographic` is true.
geometry_msgs/Point position
# Effusion rate [m3/s] (dense-rock lava volume per second), >= 0 and finite.
float64 effusion_rate
# One-sigma uncertainty of effusion_rate [m3/s], >= 0 and finite: the spread of the vent's rate over an ensemble's
# members (~ensemble/members); the deterministic forecast does not use it.
float64 effusion_rate_stddev
# Lava temperature at the vent [K]; 0 = not observed (the node's ~thermal/eruption_temperature). Used when the node
# runs thermal lava (~thermal/enabled), where it must lie above ~thermal/cooling/ambient; informational otherwise.
float64 temperature
# false: the vent has stopped erupting (it is removed; lava already erupted keeps flowing).
bool active
# true: the vent is at latitude, longitude (WGS 84 [deg]) instead of `position`; the node places it in its DEM's CRS
# (header.frame_id is then not used), and refuses it when the DEM names no CRS.
bool geographic
float64 latitude
float64 longitude
