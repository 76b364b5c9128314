# A digital elevation model on a regular grid, in the layout of nav_msgs/OccupancyGrid.
# header.frame_id: frame of info.origin: the node's map_frame (local: the DEM's CRS less its origin; also for an
# empty frame_id), its crs_frame (the DEM's CRS itself), or any frame tf2 can transform into map_frame (a turned or
# tilted frame resamples the grid onto the DEM's cells; the transform's z offset is added to the elevations).
std_msgs/Header header
# width, height [cells], resolution [m/cell] (square cells; in the unit of `crs`: [deg/cell] for a geographic crs),
# origin = pose of the lower-left corner of cell (0,0) (the south-west corner; orientation must be the identity:
# a rotated grid comes in a rotated frame instead).
nav_msgs/MapMetaData info
# Bed elevation [m], row-major from the origin: index = row * width + col, row 0 = southern row.
# NaN = no data (lava entering such a cell leaves the domain). Length must be width * height.
float32[] elevation
# Coordinate reference system of info.origin and the grid ("EPSG:n", WKT or a PROJ string); empty when unknown.
# The node compares it with its DEM's: the DEM's is taken as it is, another one (projected or geographic) is warped
# onto the DEM's grid, an invalid one is refused, and an empty one is refused unless ~terrain/assume_dem_crs says
# maps without a CRS are in the DEM's. A map in another CRS has that CRS's coordinates: it must be in the node's
# crs_frame (or frame_id empty).
string crs
# Vertical datum of the elevations ("NAVD88", "EGM96"); empty = the DEM's. One that differs from the node's
# ~terrain/vertical_datum is refused unless ~terrain/vertical_offset [m] is given (added to every elevation).
string vertical_datum
# true: this map replaces the terrain, wherever it lies. false: a map that covers the whole terrain replaces it,
# one that overlaps part of it patches the cells it covers, and one that misses it is refused.
bool replace
