# A digital elevation model on a regular grid, in the layout of nav_msgs/OccupancyGrid.
# header.frame_id: frame of info.origin (the node's map_frame, or one tf2 can transform into it).
std_msgs/Header header
# width, height [cells], resolution [m/cell] (square cells), origin = pose of the lower-left corner of cell (0,0)
# (the south-west corner; orientation must be the identity: rotated grids are not supported).
nav_msgs/MapMetaData info
# Bed elevation [m], row-major from the origin: index = row * width + col, row 0 = southern row.
# NaN = no data (lava entering such a cell leaves the domain). Length must be width * height.
float32[] elevation
# Coordinate reference system of the map frame (WKT or "EPSG:n"); empty when unknown.
string crs
