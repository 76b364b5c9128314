# Observation timeline replayed by scripts/vent_observer.py as lava_forecast/VentObservation messages.
# A HYPOTHETICAL eruption on the real post-1980 Mount St Helens terrain (see data/README.md), not a historical one.
# t: scenario time of the observation [s after the observer starts]; the observer divides it by ~time_scale
# and stamps each message with the ROS time at which it is sent. x, y: map frame (UTM 10N, NAD27) [m].
# rate, stddev: effusion rate and its one-sigma uncertainty [m3/s]; temperature [K]; active: false = vent stops.
# terrain_patch: an ESRI ASCII grid (+ .prj), path relative to this file, published as a TerrainMap (a survey).
frame_id: map
observations:
  - {t: 0.0,    vent_id: crater_floor, x: 562650.0, y: 5116370.0, rate: 50.0, stddev: 15.0, temperature: 1420.0, active: true}   # vent opens on the crater floor
  - {t: 3600.0, vent_id: crater_floor, x: 562650.0, y: 5116370.0, rate: 80.0, stddev: 20.0, temperature: 1425.0, active: true}   # rate revised upwards
  - {t: 7200.0, vent_id: north_flank,  x: 562500.0, y: 5117400.0, rate: 20.0, stddev: 8.0,  temperature: 1400.0, active: true}   # second vent in the breach
  - {t: 9000.0, terrain_patch: ../../data/mount_st_helens_crater_2007_30m/msh_crater_2007-07-05_30m_patch.asc}  # new crater survey (real: USGS, 2007-07-05)
  - {t: 10800.0, vent_id: crater_floor, x: 562650.0, y: 5116370.0, rate: 0.0, stddev: 0.0, temperature: 1300.0, active: false}  # first vent stops
