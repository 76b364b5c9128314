#!/usr/bin/python3
"""Bad inputs to forecast_node are rejected (logged, counted in diagnostics) and the node keeps serving."""
import copy
import time

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

from lava_test_support import (CRATER, CRATER_UTM, FLANK, MAP_ORIGIN, NODE, SIM_T, FloodSender, NodeTest, budget_error,
                               relative)

TERRAIN = 'rejected terrain maps'
VENT = 'rejected vent observations'


class BadInputs(NodeTest):

    def expect_total(self, n, rate, what):
        """A forecast (index >= n) whose erupted volume is rate x horizon, with a closed volume budget."""
        f = self.h.forecast_after(n, lambda f: relative(f.erupted_volume, rate * self.horizon) < 1e-6,
                                  what='a forecast of %g m3/s after %s' % (rate, what))
        self.assertLess(budget_error(f), 1e-9, what)
        return f

    def reject_vent(self, send, what):
        before = self.h.diag_int(VENT)
        send()
        self.h.wait_rejected(VENT, before)

    def reject_terrain(self, msg, what):
        before = self.h.diag_int(TERRAIN)
        self.h.terrain_pub.publish(msg)
        self.h.wait_rejected(TERRAIN, before)
        # diagnostics show the rejection as an ERROR that names it
        self.h.wait(lambda: self.h.diag.get('_level') == DiagnosticStatus.ERROR
                    and 'terrain' in self.h.diag.get('_message', ''), 5, 'an ERROR in diagnostics after ' + what)

    def test_bad_inputs_then_valid(self):
        h = self.h
        n = h.count()
        h.vent('v1', CRATER, 10.0)
        self.expect_total(n, 10.0, 'the first vent')

        # Wrong elevation length, then a valid patch (a 10 x 10 block of the lower-left corner, 5 m higher).
        good = copy.deepcopy(h.terrain)
        bad = copy.deepcopy(good)
        bad.elevation = bad.elevation[:-1]
        self.reject_terrain(bad, 'wrong elevation length')
        for field, value in (('resolution', 0.0), ('resolution', -30.0)):
            b = copy.deepcopy(good)
            setattr(b.info, field, value)
            self.reject_terrain(b, 'resolution %g' % value)
        b = copy.deepcopy(good)
        b.elevation = [float('nan')] * len(b.elevation)
        self.reject_terrain(b, 'all-NaN elevation')
        # Infinite elevations: a few in an otherwise valid patch, and a map of nothing but -inf.
        b = copy.deepcopy(good)
        b.elevation = list(b.elevation)
        for i in (5, 1000, 20000):
            b.elevation[i] = float('inf')
        self.reject_terrain(b, 'infinite elevations')
        b = copy.deepcopy(good)
        b.elevation = [float('-inf')] * len(b.elevation)
        self.reject_terrain(b, 'all -inf elevation')
        self.assertEqual(h.terrain.elevation, good.elevation, 'a rejected map changed terrain_map')

        w = good.info.width
        patch = copy.deepcopy(good)
        patch.header.stamp = rospy.Time.from_sec(SIM_T)
        patch.info.width = patch.info.height = 10
        patch.elevation = [good.elevation[r * w + c] + 5.0 for r in range(10) for c in range(10)]
        seen = h.terrain_count
        n = h.count()
        h.terrain_pub.publish(patch)
        t = h.wait(lambda: h.terrain if h.terrain_count > seen else None, 20, 'the patched terrain_map')
        self.assertEqual((t.info.width, t.info.height), (good.info.width, good.info.height))
        for r, c in ((0, 0), (9, 9), (5, 3)):
            self.assertAlmostEqual(t.elevation[r * w + c], good.elevation[r * w + c] + 5.0, places=3)
        for r, c in ((10, 10), (0, 10), (100, 100)):
            self.assertEqual(t.elevation[r * w + c], good.elevation[r * w + c])
        self.expect_total(n, 10.0, 'a terrain patch')

        # Negative and NaN rates: rejected, v1 keeps its 10 m3/s.
        self.reject_vent(lambda: h.vent('v1', CRATER, -5.0), 'negative rate')
        self.reject_vent(lambda: h.vent('v1', CRATER, float('nan')), 'NaN rate')
        n = h.count()
        h.vent('v2', FLANK, 5.0)
        self.expect_total(n, 15.0, 'a negative rate')

        # A vent off the map (south-west of its corner, the map frame's origin).
        self.reject_vent(lambda: h.vent('v3', (-100.0, -100.0), 5.0), 'vent off the map')
        # UTM coordinates sent in the local map frame: off the map too, with the hint to send them in 'utm'.
        self.reject_vent(lambda: h.vent('v3', CRATER_UTM, 5.0), 'UTM coordinates in the map frame')
        h.wait(lambda: "look like the DEM's CRS: send them in 'utm'" in h.diag.get('last rejection', ''), 5,
               'the hint in the last rejection')
        n = h.count()
        h.vent('v2', FLANK, 7.0)
        self.expect_total(n, 17.0, 'a vent off the map')

        # An unknown frame.
        self.reject_vent(lambda: h.vent('v3', FLANK, 5.0, frame='nowhere'), 'unknown frame')
        n = h.count()
        h.vent('v3', (FLANK[0] + 300.0, FLANK[1]), 3.0)
        self.expect_total(n, 20.0, 'an unknown frame')

        # A stamp far in the future.
        self.reject_vent(lambda: h.vent('v4', CRATER, 5.0, stamp=SIM_T + 1e5), 'future stamp')
        n = h.count()
        h.vent('v3', (FLANK[0] + 300.0, FLANK[1]), 0.0, active=False)
        self.expect_total(n, 17.0, 'a future stamp and a stopped vent')

        # A known frame other than map_frame: positions go through tf2 (a static transform site -> map).
        tf = TransformStamped()
        tf.header.stamp = rospy.Time.from_sec(SIM_T)
        tf.header.frame_id = 'map'
        tf.child_frame_id = 'site'
        tf.transform.translation.x, tf.transform.translation.y = FLANK[0] - 300.0, FLANK[1]
        tf.transform.rotation.w = 1.0
        tf_pub = rospy.Publisher('/tf_static', TFMessage, queue_size=1, latch=True)
        tf_pub.publish(TFMessage(transforms=[tf]))
        time.sleep(1.0)  # the node's tf2 listener takes the latched transform
        n = h.count()
        rejected = h.diag_int(VENT)
        h.vent('v5', (0.0, 0.0), 1.0, frame='site')
        self.expect_total(n, 18.0, 'a vent in a frame tf2 knows')
        self.assertEqual(h.diag_int(VENT), rejected)

        # Coordinate systems (bad_inputs.test sets ~terrain/vertical_datum NGVD29): a map without a CRS, with an
        # invalid one, in another vertical datum, or missing the DEM (in its CRS or another), and a map in another
        # CRS sent in the local map frame are rejected. Maps in another CRS come in the CRS's frame ('utm'), with
        # that CRS's coordinates.
        before = copy.deepcopy(h.terrain)

        def utm(b):
            b.header.frame_id = 'utm'
            b.info.origin.position.x += MAP_ORIGIN[0]
            b.info.origin.position.y += MAP_ORIGIN[1]
        for what, edit in (('a map without a CRS', lambda b: setattr(b, 'crs', '')),
                           ('an invalid CRS', lambda b: setattr(b, 'crs', 'EPSG:0')),
                           ('another vertical datum', lambda b: setattr(b, 'vertical_datum', 'EGM96')),
                           ('a patch that misses the DEM',
                            lambda b: setattr(b.info.origin.position, 'x', b.info.origin.position.x + 50000.0)),
                           ('a WGS 84 / UTM patch that misses the DEM',
                            lambda b: (utm(b), setattr(b, 'crs', 'EPSG:32610'),
                                       setattr(b.info.origin.position, 'y', b.info.origin.position.y - 50000.0)))):
            b = copy.deepcopy(patch)
            edit(b)
            self.reject_terrain(b, what)
        for what, edit, expect in (
                ('a WGS 84 / UTM patch in the local map frame', lambda b: setattr(b, 'crs', 'EPSG:32610'),
                 "must come in 'utm' (~crs_frame) or with an empty frame_id, not in 'map'"),
                ('UTM coordinates in the local map frame', lambda b: (utm(b), setattr(b.header, 'frame_id', 'map')),
                 "its coordinates look like the DEM's CRS: send such a map in 'utm'")):
            b = copy.deepcopy(patch)
            edit(b)
            self.reject_terrain(b, what)
            h.wait(lambda: expect in h.diag.get('last rejection', ''), 5, '"%s" in the last rejection' % expect)
        self.assertEqual(h.terrain.elevation, before.elevation, 'a rejected map changed terrain_map')
        # The same south-west block 8 m above the original, surveyed in WGS 84 / UTM 10N: its grid lies at the datum
        # shift (-93 m E, +195 m N here); warped back, it raises the block's own cells.
        b = copy.deepcopy(patch)
        utm(b)
        b.crs = 'EPSG:32610'
        b.info.origin.position.x += -93.1
        b.info.origin.position.y += 194.6
        b.elevation = [good.elevation[r * w + c] + 8.0 for r in range(10) for c in range(10)]
        seen = h.terrain_count
        h.terrain_pub.publish(b)
        t = h.wait(lambda: h.terrain if h.terrain_count > seen else None, 20, 'terrain_map after a WGS 84 patch')
        for r, c in ((3, 3), (5, 6), (6, 4)):
            self.assertAlmostEqual(t.elevation[r * w + c], good.elevation[r * w + c] + 8.0, delta=2.0)
        self.assertEqual(t.elevation[20 * w + 20], good.elevation[20 * w + 20])
        # A vent by latitude/longitude (WGS 84) erupts: the crater floor, 1 m3/s more.
        n = h.count()
        m = h.vent('v6', (0.0, 0.0), 1.0, frame='nowhere', publish=False)  # position and frame are not used
        m.geographic = True
        m.latitude, m.longitude = 46.19978273, -122.18918439
        h.vent_pub.publish(m)
        self.expect_total(n, 19.0, 'a vent by latitude/longitude')

        # A flood of terrain maps (small patches in the far south-west corner, 10 times ~max_terrain_rate):
        # the excess is dropped with a warning and counted; the node still serves vents and keeps its lava.
        rate = rospy.get_param(NODE + '/max_terrain_rate')
        flood = copy.deepcopy(patch)
        flood.info.width = flood.info.height = 3
        flood.elevation = [good.elevation[r * w + c] + 5.0 for r in range(3) for c in range(3)]
        before = h.diag_int(TERRAIN)
        dropped = h.diag_int('terrain maps dropped (flood)')
        with FloodSender('terrain', [flood] * int(10 * rate), 1.0) as sender:
            sender.start()
            seconds = sender.finish()
        # The token bucket admits at most rate * (T + 1) of the 10 * rate maps sent in T seconds, so any T under 9 s
        # still floods it.
        self.assertLess(seconds, 5.0, 'the flood took %.2f s to send' % seconds)
        h.wait(lambda: h.diag_int('terrain maps dropped (flood)') > dropped, 10, 'dropped terrain maps in diagnostics')
        self.assertGreater(h.diag_int(TERRAIN), before)
        n = h.count()
        h.vent('v5', (0.0, 0.0), 2.0, frame='site')
        self.expect_total(n, 20.0, 'a terrain flood')


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'bad_inputs', BadInputs)
