#!/usr/bin/python3
"""Terrain from standard sources, and what-if vents.

* sensor_msgs/PointCloud2 on terrain_cloud: an empty, an all-NaN and an off-the-DEM cloud are rejected and change
  nothing; a float32 cloud in a rotated, lifted tf frame, with an outlier in every cell, sets the cells it covers
  with enough points (the median: the outliers do not show) and leaves the others.
* ~load_terrain: a missing path, a file GDAL cannot read, a raster without a CRS and one that misses the DEM get
  success false and a message naming the problem, and change nothing; the bundled 2007 crater survey patches the
  crater.
* /clicked_point: a click off the DEM gives no what-if forecast; a click on it gives one on what_if/forecast with
  the what-if vent's lava added, and the nowcast's own forecasts stay as they were.
"""
import copy
import math
import os
import shutil
import tempfile
import time

import rospy
import rostest
import rospkg
from geometry_msgs.msg import PointStamped, TransformStamped
from lava_forecast.msg import FlowForecast
from lava_forecast.srv import LoadTerrain
from sensor_msgs import point_cloud2
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

from lava_test_support import CRATER, FLANK, NODE, SIM_T, NodeTest, budget_error, relative

TERRAIN = 'rejected terrain maps'
RATE = 10.0     # the observed vent [m3/s]
WHAT_IF = 20.0  # ~what_if/clicked_point_rate [m3/s]
LIFT = 40.0     # the cloud's cells are this much above the DEM [m]
# The frame of the cloud: 90 degrees about z from the map frame, 1000 m up.
DRONE_ORIGIN = (562000.0, 5116000.0, 1000.0)


def cell_of(t, x, y):
    """(col, row) in ROS order of the map cell holding (x, y)."""
    res = t.info.resolution
    return int((x - t.info.origin.position.x) // res), int((y - t.info.origin.position.y) // res)


def centre(t, c, r):
    res = t.info.resolution
    return t.info.origin.position.x + (c + 0.5) * res, t.info.origin.position.y + (r + 0.5) * res


class TerrainSources(NodeTest):

    def reject_terrain(self, send, what, expect):
        h = self.h
        before = h.diag_int(TERRAIN)
        elevation = list(h.terrain.elevation)
        send()
        h.wait_rejected(TERRAIN, before)
        h.wait(lambda: expect in h.diag.get('last rejection', ''), 5, '"%s" in the last rejection' % expect)
        self.assertEqual(list(h.terrain.elevation), elevation, what + ' changed terrain_map')

    def expect_total(self, n, rate, what):
        f = self.h.forecast_after(n, lambda f: relative(f.erupted_volume, rate * self.horizon) < 1e-6,
                                  what='a forecast of %g m3/s after %s' % (rate, what))
        self.assertLess(budget_error(f), 1e-9, what)
        return f

    def test_clouds_files_and_clicks(self):
        h = self.h
        n = h.count()
        h.vent('v1', CRATER, RATE)
        self.expect_total(n, RATE, 'the first vent')
        self.clouds()
        self.files()
        self.clicks()

    def clouds(self):
        h = self.h
        base = copy.deepcopy(h.terrain)
        w = base.info.width
        pub = rospy.Publisher('terrain_cloud', point_cloud2.PointCloud2, queue_size=4)
        h.wait(lambda: pub.get_num_connections() > 0, 20, 'the node on terrain_cloud')

        def header(frame):
            return Header(stamp=rospy.Time.from_sec(h.sim_t), frame_id=frame)

        nan = float('nan')
        def send(points, frame='map'):
            return lambda: pub.publish(point_cloud2.create_cloud_xyz32(header(frame), points))

        self.reject_terrain(send([]), 'an empty cloud', 'the point cloud holds no points')
        self.reject_terrain(send([(nan, nan, nan)] * 100), 'a NaN cloud', '100 points are all NaN or infinite')
        self.reject_terrain(send([(0.0, 0.0, 10.0)] * 50), 'a cloud off the DEM', 'lies on the terrain')

        tf = TransformStamped()
        tf.header.stamp = rospy.Time.from_sec(SIM_T)
        tf.header.frame_id = 'map'
        tf.child_frame_id = 'drone'
        tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = DRONE_ORIGIN
        tf.transform.rotation.z, tf.transform.rotation.w = math.sin(math.pi / 4), math.cos(math.pi / 4)
        tf_pub = rospy.Publisher('/tf_static', TFMessage, queue_size=1, latch=True)
        tf_pub.publish(TFMessage(transforms=[tf]))
        time.sleep(1.0)  # the node's tf2 listener takes the latched transform

        # 6 x 6 cells on the flank, far from the vent: 7 points a cell on the DEM + LIFT and one 30 m tree; the
        # column east of them gets 2 points a cell, fewer than ~terrain/cloud_min_points.
        c0, r0 = cell_of(base, *FLANK)
        points = []
        for r in range(r0, r0 + 6):
            for c in range(c0, c0 + 7):
                per = 8 if c < c0 + 6 else 2
                x0, y0 = centre(base, c, r)
                z = base.elevation[r * w + c] + LIFT
                for k in range(per):
                    x, y = x0 + 9.0 * (k % 3 - 1), y0 + 9.0 * (k // 3 % 3 - 1)
                    zk = z + 30.0 if k == 7 else z
                    # map -> drone: rotate -90 degrees about z after removing the origin
                    dx, dy = x - DRONE_ORIGIN[0], y - DRONE_ORIGIN[1]
                    points.append((dy, -dx, zk - DRONE_ORIGIN[2]))
        seen = h.terrain_count
        n = h.count()
        send(points, 'drone')()
        t = h.wait(lambda: h.terrain if h.terrain_count > seen else None, 20, 'terrain_map after the cloud')
        for r in range(r0 - 1, r0 + 8):
            for c in range(c0 - 1, c0 + 8):
                i = r * w + c
                if r0 <= r < r0 + 6 and c0 <= c < c0 + 6:
                    # float32 coordinates a few km from the drone: centimetres; the tree moves no median
                    self.assertAlmostEqual(t.elevation[i], base.elevation[i] + LIFT, delta=0.05,
                                           msg='cell %d, %d of the cloud' % (c, r))
                else:
                    self.assertEqual(t.elevation[i], base.elevation[i], 'cell %d, %d outside the cloud' % (c, r))
        self.expect_total(n, RATE, 'a terrain cloud')

    def files(self):
        h = self.h
        srv_name = NODE + '/load_terrain'
        rospy.wait_for_service(srv_name, timeout=30)
        load = rospy.ServiceProxy(srv_name, LoadTerrain)
        pkg = rospkg.RosPack().get_path('lava_forecast')
        prj = os.path.join(pkg, 'data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.prj')
        tmp = tempfile.mkdtemp(prefix='lava_load_terrain_')
        try:
            def asc(name, x0, y0, with_prj):
                path = os.path.join(tmp, name + '.asc')
                with open(path, 'w') as f:
                    f.write('ncols 4\nnrows 4\nxllcorner %f\nyllcorner %f\ncellsize 30\n' % (x0, y0))
                    f.write('\n'.join(' '.join(['1500'] * 4) for _ in range(4)) + '\n')
                if with_prj:
                    shutil.copy(prj, os.path.join(tmp, name + '.prj'))
                return path

            junk = os.path.join(tmp, 'junk.tif')
            with open(junk, 'w') as f:
                f.write('not a raster\n')
            elevation = list(h.terrain.elevation)
            before = h.diag_int(TERRAIN)
            for path, expect in ((os.path.join(tmp, 'nowhere.tif'), 'does not exist'),
                                 (junk, 'cannot read raster'),
                                 (asc('bare', 562500.0, 5116500.0, False), 'names no CRS'),
                                 (asc('far', 600000.0, 5116500.0, True), 'does not overlap the terrain')):
                res = load(path=path, replace=False, vertical_datum='')
                self.assertFalse(res.success, path)
                self.assertIn(expect, res.message)
            h.wait_rejected(TERRAIN, before + 3)
            self.assertEqual(list(h.terrain.elevation), elevation, 'a refused file changed terrain_map')

            # The USGS survey of the crater (2007), an ESRI ASCII grid with its .prj: a patch of the crater floor.
            survey = os.path.join(pkg, 'data/mount_st_helens_crater_2007_30m/msh_crater_2007-07-05_30m_patch.asc')
            t0 = h.terrain
            c, r = cell_of(t0, *CRATER)
            self.assertLess(t0.elevation[r * t0.info.width + c], 1900.0)
            seen = h.terrain_count
            n = h.count()
            res = load(path=survey, replace=False, vertical_datum='')
            self.assertTrue(res.success, res.message)
            self.assertIn('patch of 68 x 80 cells', res.message)
            t = h.wait(lambda: h.terrain if h.terrain_count > seen else None, 20, 'terrain_map after load_terrain')
            self.assertEqual((t.info.width, t.info.height), (t0.info.width, t0.info.height))
            self.assertGreater(t.elevation[r * t.info.width + c], 2100.0)  # the 2007 dome under the old floor
            self.expect_total(n, RATE, 'load_terrain')
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def clicks(self):
        h = self.h
        what_ifs = []
        rospy.Subscriber('what_if/forecast', FlowForecast, what_ifs.append, queue_size=4)
        pub = rospy.Publisher('/clicked_point', PointStamped, queue_size=4)
        h.wait(lambda: pub.get_num_connections() > 0, 20, 'the node on /clicked_point')
        n = h.count()

        def click(x, y):
            p = PointStamped()
            p.header.stamp = rospy.Time.from_sec(h.sim_t)
            p.header.frame_id = 'map'
            p.point.x, p.point.y = x, y
            pub.publish(p)

        click(0.0, 0.0)  # off the DEM: refused with a warning, no forecast
        click(*FLANK)
        f = h.wait(lambda: what_ifs[0] if what_ifs else None, 120, 'a what-if forecast')
        time.sleep(2.0)
        self.assertEqual(len(what_ifs), 1, 'a click off the DEM gave a what-if forecast')
        self.assertLess(relative(f.erupted_volume, (RATE + WHAT_IF) * self.horizon), 1e-6)
        self.assertLess(budget_error(f), 1e-9)
        self.assertEqual(h.count(), n, 'a click started a regular forecast')
        t = h.terrain
        c, r = cell_of(t, *FLANK)
        self.assertGreater(f.max_thickness[r * t.info.width + c], 0.1)

        # The nowcast knows nothing of it: its next forecast has the observed vent alone, dry at the click.
        res, _ = h.service('run_forecast')
        self.assertTrue(res.success)
        g = self.expect_total(n, RATE, 'a what-if forecast')
        self.assertEqual(g.max_thickness[r * t.info.width + c], 0.0)


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'terrain_sources', TerrainSources)
