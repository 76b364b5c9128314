# Default scene: a HYPOTHETICAL basaltic eruption on the real post-1980 Mount St Helens terrain (USGS 30 m DEM,
# see data/README.md). Not a historical lava flow.
terrain: {file: ../../data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif}
vents:
  - {id: crater_floor, x: 562650.0, y: 5116370.0, rate: 50.0, start: 0.0, end: 21600.0}  # m, m, m3/s, s, s
lava: {density: 2600.0, viscosity: 1000.0}   # kg/m3, Pa s: fluid, crystal-bearing basalt
duration: 21600.0                             # 6 h
solver: {backend: auto, velocity: green, kernel: exact, wall_budget: 120}  # the finest spacing ready in ~2 min
output: {arrival_threshold: 0.1}
