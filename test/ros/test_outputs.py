#!/usr/bin/python3
"""What a ROS user gets of each forecast (docs/ros_node.md, "Stamps" and "Forecast archive"): the first vent
observation, stamped long before the clock (a bag played without --clock), is taken at the clock; forecasts are
latched and carry the vents, threshold and spacing they ran with; forecast, inundation, markers and particles carry
one stamp, the forecast's start; ~output_dir keeps a folder per forecast named by its UTC start, `latest` and the
~output_keep newest."""
import json
import math
import os
import shutil
import threading
import time

import rospy
import rostest
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray
from lava_forecast.msg import FlowForecast

from lava_test_support import CRATER, CRATER_UTM, NODE, SIM_T, NodeTest, relative

RATE = 50.0


def utc_folder(t):
    return time.strftime('%Y-%m-%dT%H-%M-%SZ', time.gmtime(int(t)))


class Outputs(NodeTest):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        # The archive of an earlier run would hide this one's folders; the node writes only on forecasts.
        cls.archive = rospy.get_param(NODE + '/output_dir')
        cls.max_past = rospy.get_param(NODE + '/max_past_stamp')
        shutil.rmtree(cls.archive, ignore_errors=True)
        cls.lock = threading.Lock()
        cls.cloud_stamps, cls.marker_stamps = [], []
        rospy.Subscriber('particles', PointCloud2, cls._on_cloud, queue_size=5)
        rospy.Subscriber('markers', MarkerArray, cls._on_markers, queue_size=5)
        cls.h.wait(lambda: cls.h.vent_pub.get_num_connections() > 0, 30, 'the vents publisher')

    @classmethod
    def _on_cloud(cls, m):
        with cls.lock:
            cls.cloud_stamps.append(m.header.stamp.to_sec())
            cls.last_cloud = m

    @classmethod
    def _on_markers(cls, m):
        stamps = {mk.header.stamp.to_sec() for mk in m.markers if mk.ns == 'lava_surface'}
        with cls.lock:
            cls.marker_stamps.extend(stamps)

    def stamped(self, stamps, t, what):
        def seen():
            with self.lock:
                return any(abs(s - t) < 1e-6 for s in stamps)
        self.h.wait(seen, 30, what)

    def test_1_old_first_stamp_is_taken_at_the_clock(self):
        h = self.h
        n = h.count()
        stamp = SIM_T - 5 * self.max_past  # far older than ~max_past_stamp: a bag's stamp against another clock
        h.vent('crater_floor', CRATER, RATE, stamp=stamp)
        f = h.forecast_after(n, lambda f: f.erupted_volume > 0, what='a forecast with lava')
        self.assertAlmostEqual(f.header.stamp.to_sec(), SIM_T, places=6)
        expected = RATE * self.horizon
        self.assertLess(relative(f.erupted_volume, expected), 1e-6,
                        'erupted %r: the eruption should start at the clock (%r), not at the stamp (%r = %r)'
                        % (f.erupted_volume, expected, stamp, RATE * (SIM_T - stamp + self.horizon)))

    def test_2_forecast_carries_what_it_ran_with(self):
        f = self.h.latest
        self.assertEqual(list(f.vent_ids), ['crater_floor'])
        self.assertEqual(len(f.vent_positions), 1)
        self.assertAlmostEqual(f.vent_positions[0].x, CRATER[0])
        self.assertAlmostEqual(f.vent_positions[0].y, CRATER[1])
        self.assertGreater(f.vent_positions[0].z, 1000.0, 'z: the terrain under the vent (the crater floor)')
        self.assertEqual(list(f.vent_rates), [RATE])
        self.assertAlmostEqual(f.vent_rate_stddevs[0], 0.1 * RATE)  # the harness's 10 %
        self.assertAlmostEqual(f.arrival_threshold, 0.1)
        self.assertGreater(f.particle_spacing, 0.0)

    def test_3_one_stamp_for_every_output(self):
        h = self.h
        t = SIM_T + 60.0
        h.set_clock(t)
        n = h.count()
        res, _ = h.service('run_forecast')
        self.assertTrue(res.success)
        f = h.forecast_after(n, lambda f: abs(f.header.stamp.to_sec() - t) < 1e-6, what='a forecast at SIM_T + 60')
        self.stamped(self.cloud_stamps, t, 'a particle cloud stamped with the forecast start')
        self.stamped(self.marker_stamps, t, 'markers stamped with the forecast start')
        h.wait(lambda: h.inundation is not None and abs(h.inundation.header.stamp.to_sec() - t) < 1e-6, 20,
               'an inundation grid stamped with the forecast start')
        with self.lock:
            late = [s for s in self.cloud_stamps if s > t + 1e-6]
        self.assertEqual(late, [], 'particle clouds stamped after the forecast start (start + horizon?)')
        # The particles are in the local map frame (float32 keeps millimetres there), around the vent.
        with self.lock:
            cloud = self.last_cloud
        xy = list(point_cloud2.read_points(cloud, field_names=('x', 'y')))
        self.assertTrue(xy)
        self.assertLess(max(math.hypot(x - CRATER[0], y - CRATER[1]) for x, y in xy), 2000.0)
        self.assertAlmostEqual(f.horizon, self.horizon)

    def test_4_forecast_is_latched(self):
        got = []
        sub = rospy.Subscriber('forecast', FlowForecast, got.append, queue_size=1)
        n = self.h.count()
        self.h.wait(lambda: got, 20, 'the latched forecast on a new subscription')
        sub.unregister()
        self.assertEqual(self.h.count(), n, 'a new forecast came: the test cannot tell latching from it')
        self.assertEqual(got[0].header.stamp, self.h.latest.header.stamp)

    def test_5_archive_keeps_the_newest_folders_and_latest(self):
        h = self.h
        t = SIM_T + 120.0
        h.set_clock(t)
        n = h.count()
        res, _ = h.service('run_forecast')
        self.assertTrue(res.success)
        h.forecast_after(n, lambda f: abs(f.header.stamp.to_sec() - t) < 1e-6, what='a forecast at SIM_T + 120')
        folders = sorted(d for d in os.listdir(self.archive) if not d.startswith('.') and d != 'latest')
        # Three forecasts (SIM_T, + 60, + 120), ~output_keep = 2. SIM_T = 1000 s of ROS time: 1970-01-01T00:16:40Z.
        self.assertEqual(folders, [utc_folder(SIM_T + 60), utc_folder(SIM_T + 120)])
        latest = os.path.join(self.archive, 'latest')
        self.assertTrue(os.path.islink(latest))
        self.assertEqual(os.readlink(latest), utc_folder(t))
        for name in ('thickness.tif', 'max_thickness.tif', 'arrival_time.tif', 'forecast.png', 'forecast.pgw',
                     'forecast.gpkg', 'forecast.kmz', 'summary.json'):
            self.assertTrue(os.path.isfile(os.path.join(latest, name)), name)
        with open(os.path.join(latest, 'summary.json')) as fh:
            s = json.load(fh)
        self.assertAlmostEqual(s['stamp_s'], t)
        self.assertEqual(s['provenance']['forecast_start_utc'], '1970-01-01T00:18:40Z')
        self.assertEqual(s['provenance']['dem']['crs_epsg'], 26710)
        self.assertEqual([v['id'] for v in s['provenance']['vents']], ['crater_floor'])
        # Files are GIS products: in the DEM's CRS, not the node's local map frame.
        self.assertAlmostEqual(s['provenance']['vents'][0]['x_m'], CRATER_UTM[0], places=6)
        self.assertAlmostEqual(s['provenance']['vents'][0]['y_m'], CRATER_UTM[1], places=6)


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'outputs', Outputs)
