# One observation of an eruptive vent. The latest accepted observation of a vent_id holds until the next one.
# header.stamp: time the observation refers to (the rate applies from then on); header.frame_id: frame of position.
std_msgs/Header header
# Identifies the vent across observations (non-empty).
string vent_id
# Vent position; x, y are used, z is ignored (the vent sits on the terrain).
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
