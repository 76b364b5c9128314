# The default scene with cooling lava (docs/method.md, "Rheology and cooling laws"): a HYPOTHETICAL basaltic
# eruption on the real post-1980 Mount St Helens terrain (USGS 30 m DEM, see data/README.md).
# Mauna Ulu VFT melt viscosity, a Dragoni yield strength from a 1200 C liquidus, half the surface crusted at
# 1000 C, and lava at rest below 1000 C turning to rock.
terrain: {file: ../../data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif}
vents:
  - {id: crater_floor, x: 562650.0, y: 5116370.0, rate: 50.0, start: 0.0, end: 21600.0, temperature: 1423.15}
lava: {density: 2600.0, viscosity: 1000.0}   # the numerics' estimate; the thermal law sets the lava's own
thermal:
  eruption_temperature: 1423.15                          # [K] (1150 C)
  solidus: 1273.15                                       # [K]
  viscosity: {law: vft, A: -4.7, B: 5429.7, C: 595.5}    # Mauna Ulu 1974 (PyFLOWGO)
  yield: {law: dragoni, liquidus: 1473.15}
  cooling: {emissivity: 0.95, crust_fraction: 0.5, crust_temperature: 1273.15}
duration: 21600.0                                        # 6 h
solver: {backend: auto}
output: {arrival_threshold: 0.1}
