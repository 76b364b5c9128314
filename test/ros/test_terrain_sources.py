#!/usr/bin/python3
"""Terrain from standard sources, and what-if vents.

* sensor_msgs/PointCloud2 on terrain_cloud: an empty, an all-NaN and an off-the-DEM cloud are rejected and change
  nothing; a float32 cloud in a rotated, lifted tf frame, with an outlier in every cell, sets the cells it covers
  with enough points (the median: the outliers do not show) and leaves the others.
* ~load_terrain: a missing path, a file GDAL cannot read, a raster without a CRS and one that misses the DEM get
  success false and a message naming the problem, and change nothing; the bundled 2007 crater survey patches the
  crater.
* TerrainMap in tf2 frames: a map in a frame turned 30 degrees and lifted 25 m lands where tf2 says (resampled onto
  the DEM's cells); a map that comes before its frame's transform waits for it and is then taken; one whose
  transform never comes is refused after ~terrain/tf_wait.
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
from lava_forecast.msg import FlowForecast, TerrainMap
from lava_forecast.srv import LoadTerrain
from sensor_msgs import point_cloud2
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

from lava_test_support import CRATER, FLANK, NODE, SIM_T, NodeTest, budget_error, local, relative

TERRAIN = 'rejected terrain maps'
RATE = 10.0     # the observed vent [m3/s]
WHAT_IF = 20.0  # ~what_if/clicked_point_rate [m3/s]
LIFT = 40.0     # the cloud's cells are this much above the DEM [m]
# The frame of the cloud: 90 degrees about z from the map frame, 1000 m up (UTM 562000 E, 5116000 N).
DRONE_ORIGIN = local((562000.0, 5116000.0)) + (1000.0,)
# The frame of a survey grid: 30 degrees about z from the map frame, 25 m up, near the DEM's south-west corner.
SURVEY_ORIGIN, SURVEY_YAW, SURVEY_DZ = (1500.0, 1500.0), math.radians(30.0), 25.0


def transform(parent, child, xyz, yaw, stamp=SIM_T):
    t = TransformStamped()
    t.header.stamp = rospy.Time.from_sec(stamp)
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = xyz
    t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return t


def grid_map(frame, stamp, cols, rows, x0, y0, z, crs):
    """A TerrainMap of cols x rows cells of 30 m from (x0, y0) in `frame`, elevation z(x, y) at cell centres."""
    m = TerrainMap()
    m.header.stamp = rospy.Time.from_sec(stamp)
    m.header.frame_id = frame
    m.info.resolution = 30.0
    m.info.width, m.info.height = cols, rows
    m.info.origin.position.x, m.info.origin.position.y = x0, y0
    m.info.origin.orientation.w = 1.0
    m.elevation = [z(x0 + (c + 0.5) * 30.0, y0 + (r + 0.5) * 30.0) for r in range(rows) for c in range(cols)]
    m.crs = crs
    return m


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
        self.frames()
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
        self.reject_terrain(send([(-500.0, -500.0, 10.0)] * 50), 'a cloud off the DEM', 'lies on the terrain')

        self.tf_static = [transform('map', 'drone', DRONE_ORIGIN, math.pi / 2)]
        self.tf_pub = rospy.Publisher('/tf_static', TFMessage, queue_size=1, latch=True)
        self.tf_pub.publish(TFMessage(transforms=self.tf_static))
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

    def frames(self):
        h = self.h
        base = copy.deepcopy(h.terrain)
        w = base.info.width
        dyn_pub = rospy.Publisher('/tf', TFMessage, queue_size=4)
        h.wait(lambda: dyn_pub.get_num_connections() > 0, 20, "the node's tf2 listener on /tf")

        # 8 x 5 cells of 30 m in 'survey', rising 2 m per metre east of its own frame: turned and lifted by tf2.
        self.tf_static.append(transform('map', 'survey', SURVEY_ORIGIN + (SURVEY_DZ,), SURVEY_YAW))
        self.tf_pub.publish(TFMessage(transforms=self.tf_static))
        time.sleep(1.0)
        seen, n = h.terrain_count, h.count()
        h.terrain_pub.publish(grid_map('survey', h.sim_t, 8, 5, 0.0, 0.0, lambda x, y: 3000.0 + 2.0 * x, base.crs))
        t = h.wait(lambda: h.terrain if h.terrain_count > seen else None, 20, 'terrain_map after the turned survey')
        cos, sin = math.cos(SURVEY_YAW), math.sin(SURVEY_YAW)
        inside = 0
        for r in range(40, 70):
            for c in range(40, 70):
                X, Y = centre(base, c, r)
                dx, dy = X - SURVEY_ORIGIN[0], Y - SURVEY_ORIGIN[1]
                x, y = cos * dx + sin * dy, -sin * dx + cos * dy  # the DEM cell's centre in 'survey'
                i = r * w + c
                if 16.0 < x < 240.0 - 16.0 and 16.0 < y < 150.0 - 16.0:  # between the survey's cell centres
                    self.assertAlmostEqual(t.elevation[i], 3000.0 + 2.0 * x + SURVEY_DZ, delta=0.01,
                                           msg='cell %d, %d under the survey' % (c, r))
                    inside += 1
                elif not (-1.0 < x < 241.0 and -1.0 < y < 151.0):  # off its footprint
                    self.assertEqual(t.elevation[i], base.elevation[i], 'cell %d, %d off the survey' % (c, r))
        self.assertGreater(inside, 20)
        self.expect_total(n, RATE, 'a turned survey')

        # A survey in 'late', whose transform comes after it: it waits (nothing changes, nothing is refused) ...
        base = copy.deepcopy(h.terrain)
        before, seen, n = h.diag_int(TERRAIN), h.terrain_count, h.count()
        h.terrain_pub.publish(grid_map('late', h.sim_t, 3, 3, 0.0, 0.0, lambda x, y: 2900.0, base.crs))
        time.sleep(1.5)
        self.assertEqual(h.terrain_count, seen, 'a map whose transform has not come was taken')
        self.assertEqual(h.diag_int(TERRAIN), before, 'a map whose transform has not come yet was refused')
        # ... and lands when the transform (at its stamp) arrives: DEM cells 80 .. 82 east, 50 .. 52 north.
        dyn_pub.publish(TFMessage(transforms=[transform('map', 'late', (2400.0, 1500.0, 0.0), 0.0, h.sim_t)]))
        t = h.wait(lambda: h.terrain if h.terrain_count > seen else None, 20, 'terrain_map after the late transform')
        for r in range(49, 54):
            for c in range(79, 84):
                i = r * w + c
                self.assertEqual(t.elevation[i], 2900.0 if 50 <= r <= 52 and 80 <= c <= 82 else base.elevation[i],
                                 'cell %d, %d of the late survey' % (c, r))
        self.expect_total(n, RATE, 'a late survey')

        # A map in a frame nobody publishes: refused after ~terrain/tf_wait.
        wait = rospy.get_param(NODE + '/terrain/tf_wait')
        t0 = time.time()
        self.reject_terrain(lambda: h.terrain_pub.publish(grid_map('nowhere', h.sim_t, 3, 3, 0.0, 0.0,
                                                                   lambda x, y: 100.0, base.crs)),
                            'a map in an unknown frame', "no transform from 'nowhere' to 'map'")
        self.assertGreater(time.time() - t0, 0.8 * wait)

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

        click(-500.0, -500.0)  # off the DEM (south-west of its corner): refused with a warning, no forecast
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
