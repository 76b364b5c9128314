#!/usr/bin/env python3
# Writes the seed corpus of the ROS message fuzz targets (test/fuzz/corpus/{terrain_msg,vent_msg,cloud_msg}) from a
# built devel space: run from the repository root after ./scripts/test has built it.
import io, math, sys
sys.path.insert(0, 'devel/lib/python3/dist-packages')
from lava_forecast.msg import TerrainMap, VentObservation
def save(path, m):
    b = io.BytesIO(); m.serialize(b); open(path, 'wb').write(b.getvalue())
def terrain(w, h, res, x0, y0, f, crs='', datum='', replace=False):
    m = TerrainMap(); m.header.frame_id = 'map'; m.info.width = w; m.info.height = h; m.info.resolution = res
    m.info.origin.position.x = x0; m.info.origin.position.y = y0; m.info.origin.orientation.w = 1.0
    m.elevation = [f(c, r) for r in range(h) for c in range(w)]; m.crs = crs; m.vertical_datum = datum
    m.replace = replace; return m
d = 'test/fuzz/corpus/terrain_msg/'
save(d + 'patch_4x4', terrain(4, 4, 10.0, 100.0, 100.0, lambda c, r: 450.0 + c + r))
save(d + 'replace_covering', terrain(8, 8, 50.0, -20.0, -20.0, lambda c, r: 400.0 - c, 'EPSG:32610'))
save(d + 'patch_nan_cells', terrain(3, 3, 10.0, 150.0, 150.0, lambda c, r: float('nan') if c == r else 480.0))
save(d + 'all_nan', terrain(2, 2, 10.0, 0.0, 0.0, lambda c, r: float('nan')))
save(d + 'infinite_cell', terrain(2, 2, 10.0, 0.0, 0.0, lambda c, r: float('inf') if c else 1.0))
save(d + 'off_the_map', terrain(3, 3, 10.0, 5000.0, 5000.0, lambda c, r: 1.0))
save(d + 'vent_on_nodata', terrain(64, 64, 5.0, 0.0, 0.0, lambda c, r: float('nan') if abs(c - 32) < 3 and abs(r - 32) < 3 else 1.0))
m = terrain(3, 3, 10.0, 0.0, 0.0, lambda c, r: 1.0); m.elevation = m.elevation[:5]; save(d + 'short_elevation', m)
m = terrain(3, 3, 0.0, 0.0, 0.0, lambda c, r: 1.0); save(d + 'zero_resolution', m)
m = terrain(3, 3, 10.0, 0.0, 0.0, lambda c, r: 1.0); m.info.origin.orientation.z = 0.7; save(d + 'rotated', m)
save(d + 'other_crs', terrain(4, 4, 10.0, 100.0, 100.0, lambda c, r: 450.0, 'EPSG:32610'))
save(d + 'invalid_crs', terrain(4, 4, 10.0, 100.0, 100.0, lambda c, r: 450.0, 'EPSG:0'))
save(d + 'wkt_crs', terrain(2, 2, 0.0001, -122.2, 46.2, lambda c, r: 450.0, 'GEOGCS["WGS 84",DATUM["WGS_1984",'
     'SPHEROID["WGS 84",6378137,298.257223563]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]]'))
save(d + 'same_vertical_datum', terrain(4, 4, 10.0, 100.0, 100.0, lambda c, r: 450.0, '', 'navd 88'))
save(d + 'other_vertical_datum', terrain(4, 4, 10.0, 100.0, 100.0, lambda c, r: 450.0, '', 'EGM96'))
save(d + 'replace_elsewhere', terrain(3, 3, 10.0, 5000.0, 5000.0, lambda c, r: 1.0, '', '', True))
d = 'test/fuzz/corpus/vent_msg/'
def vent(i, x, y, q, active=True, frame='map', lonlat=None):
    v = VentObservation(); v.header.frame_id = frame; v.vent_id = i; v.position.x = x; v.position.y = y
    v.effusion_rate = q; v.effusion_rate_stddev = 0.1 * q if math.isfinite(q) else 0.0; v.temperature = 1400.0
    v.active = active
    if lonlat:
        v.geographic = True; v.longitude, v.latitude = lonlat
    return v
save(d + 'crater', vent('crater', 160.0, 160.0, 20.0))
save(d + 'stopped', vent('crater', 160.0, 160.0, 0.0, False))
save(d + 'negative_rate', vent('crater', 160.0, 160.0, -1.0))
save(d + 'nan_rate', vent('crater', 160.0, 160.0, float('nan')))
save(d + 'off_the_map', vent('flank', -100.0, 50.0, 5.0))
save(d + 'on_nodata', vent('corner', 5.0, 315.0, 5.0))
save(d + 'empty_id', vent('', 160.0, 160.0, 5.0))
save(d + 'infinite_position', vent('x', float('inf'), 0.0, 5.0))
save(d + 'geographic', vent('crater', 0.0, 0.0, 20.0, lonlat=(-122.18918, 46.19978)))
save(d + 'geographic_off_globe', vent('crater', 0.0, 0.0, 20.0, lonlat=(-122.2, 96.0)))
d = 'test/fuzz/corpus/cloud_msg/'
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointField
from std_msgs.msg import Header
def cloud(points, frame='sensor', fields=None):
    f = fields or [PointField('x', 0, PointField.FLOAT32, 1), PointField('y', 4, PointField.FLOAT32, 1),
                   PointField('z', 8, PointField.FLOAT32, 1)]
    return point_cloud2.create_cloud(Header(frame_id=frame), f, points)
grid = [(10.0 * (k % 8) - 40.0, 10.0 * (k // 8 % 8) - 40.0, 100.0 - k % 5) for k in range(192)]
save(d + 'xyz32', cloud(grid))
save(d + 'xyz64_padded', cloud([p + (7.0,) for p in grid], fields=[
    PointField('z', 0, PointField.FLOAT64, 1), PointField('intensity', 8, PointField.FLOAT32, 1),
    PointField('x', 16, PointField.FLOAT64, 1), PointField('y', 24, PointField.FLOAT64, 1)]))
save(d + 'nan_points', cloud([(float('nan'),) * 3] * 20))
save(d + 'empty', cloud([]))
save(d + 'off_the_map', cloud([(5000.0, 5000.0, 1.0)] * 10))
save(d + 'sparse', cloud(grid[:8]))
save(d + 'no_z', cloud([(1.0, 2.0)] * 4, fields=[PointField('x', 0, PointField.FLOAT32, 1),
                                                  PointField('y', 4, PointField.FLOAT32, 1)]))
save(d + 'int_x', cloud([(1, 2.0, 3.0)] * 4, fields=[PointField('x', 0, PointField.INT32, 1),
    PointField('y', 4, PointField.FLOAT32, 1), PointField('z', 8, PointField.FLOAT32, 1)]))
m = cloud(grid); m.is_bigendian = True; save(d + 'big_endian', m)
m = cloud(grid); m.height, m.width, m.row_step = 8, 24, 24 * 12; save(d + 'organised', m)
m = cloud(grid); m.data = m.data[:100]; save(d + 'truncated', m)
