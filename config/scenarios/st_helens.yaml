# Observation timeline replayed by scripts/vent_observer.py as lava_forecast/VentObservation messages.
# A HYPOTHETICAL eruption on the real post-1980 Mount St Helens terrain (see data/README.md), not a historical one.
# t: scenario time of the observation [s after the observer starts]; the observer divides it by ~time_scale
# and stamps each message with the ROS time at which it is sent. x, y: in frame_id [m], here 'utm', the node's
# ~crs_frame (the DEM's NAD27 / UTM 10N itself; the node's 'map' frame is local, its origin the DEM's south-west
# corner); or lat, lon instead: WGS 84 [deg], sent as a geographic VentObservation (the node transforms the datum).
# rate, stddev: effusion rate and its one-sigma uncertainty [m3/s]; temperature [K]; active: false = vent stops.
# terrain_patch: an ESRI ASCII grid (+ .prj), path relative to this file, published as a TerrainMap (a survey) in
# frame_id, with the grid's own coordinates.
frame_id: utm
observations:
  - {t: 0.0,    vent_id: crater_floor, x: 562650.0, y: 5116370.0, rate: 50.0, stddev: 15.0, temperature: 1420.0, active: true}   # vent opens on the crater floor
  - {t: 3600.0, vent_id: crater_floor, x: 562650.0, y: 5116370.0, rate: 80.0, stddev: 20.0, temperature: 1425.0, active: true}   # rate revised upwards
  - {t: 7200.0, vent_id: north_flank,  lat: 46.20906563, lon: -122.19099233, rate: 20.0, stddev: 8.0, temperature: 1400.0, active: true}  # second vent in the breach, by GPS (562500 E, 5117400 N in NAD27)
  - {t: 9000.0, terrain_patch: ../../data/mount_st_helens_crater_2007_30m/msh_crater_2007-07-05_30m_patch.asc}  # new crater survey (real: USGS, 2007-07-05)
  - {t: 10800.0, vent_id: crater_floor, x: 562650.0, y: 5116370.0, rate: 0.0, stddev: 0.0, temperature: 1300.0, active: false}  # first vent stops
