# A probabilistic version of the default scene (docs/method.md, "Ensembles"): 16 members over 1 h, each with its
# own rate (50 +- 10 m3/s), vent position (+- 30 m), viscosity (x 10^(+-0.2)) and DEM (+- 1 m, correlated over
# 90 m). A HYPOTHETICAL eruption on the real post-1980 Mount St Helens terrain (USGS 30 m DEM, see data/README.md).
# CPU backend on the 2-core VM (2026-12-16): 28 s for the deterministic hour, 446 s for the 16 members, 2 at a time.
terrain: {file: ../../data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif}
vents:
  - {id: crater_floor, x: 562650.0, y: 5116370.0, rate: 50.0, rate_stddev: 10.0, start: 0.0, end: 3600.0}
lava: {density: 2600.0, viscosity: 1000.0}
duration: 3600.0                             # 1 h
solver: {backend: auto, particle_spacing: 30.0}
output: {arrival_threshold: 0.1}
ensemble: {members: 16, seed: 1, vent_position_stddev: 30.0, viscosity_log10_stddev: 0.2,
           dem_noise: {amplitude: 1.0, correlation_length: 90.0}}
