#!/usr/bin/python3
"""Nominal rostest of forecast_node: a vent gives a forecast with the right volume; ~run_forecast; ~reset."""
import math

import rospy
import rostest
from std_srvs.srv import Trigger

from lava_test_support import CRATER, CRATER_UTM, MAP_ORIGIN, NODE, SIM_T, NodeTest, budget_error, relative

RATE = 50.0


class Nominal(NodeTest):

    def test_1_vent_gives_forecast(self):
        h = self.h
        n = h.count()
        h.vent('crater_floor', CRATER, RATE)
        f = h.forecast_after(n, lambda f: f.erupted_volume > 0, what='a forecast with lava')
        expected = RATE * self.horizon
        self.assertLess(relative(f.erupted_volume, expected), 1e-6,
                        'erupted %r, expected rate x horizon = %r' % (f.erupted_volume, expected))
        self.assertLess(budget_error(f), 1e-9, 'erupted != resident + outflow')
        self.assertAlmostEqual(f.horizon, self.horizon)
        self.assertAlmostEqual(f.header.stamp.to_sec(), SIM_T, places=6)
        self.assertEqual(f.header.frame_id, 'map')
        t = h.terrain
        # The map frame is local: its origin is the DEM's south-west corner, served as utm -> map on /tf_static.
        self.assertEqual((t.info.origin.position.x, t.info.origin.position.y), (0.0, 0.0))
        origin = h.map_frame('utm', 'map')
        self.assertEqual((origin.translation.x, origin.translation.y, origin.translation.z), MAP_ORIGIN + (0.0,))
        self.assertEqual(origin.rotation.w, 1.0)
        self.assertEqual((f.info.width, f.info.height), (t.info.width, t.info.height))
        self.assertAlmostEqual(f.info.origin.position.x, t.info.origin.position.x)
        self.assertAlmostEqual(f.info.origin.position.y, t.info.origin.position.y)
        cells = f.info.width * f.info.height
        for layer in ('thickness', 'max_thickness', 'arrival_time', 'inundation_probability'):
            self.assertEqual(len(getattr(f, layer)), cells, layer)
        self.assertGreater(f.particles, 0)
        self.assertGreater(f.wall_time, 0)
        self.assertGreater(f.speedup, 0)
        # What it ran with: the threshold, the spacing (a quarter to half a DEM cell by default) and the error expected there.
        self.assertAlmostEqual(f.arrival_threshold, 0.1)
        self.assertTrue(f.info.resolution / 4 <= f.particle_spacing <= f.info.resolution / 2, f.particle_spacing)
        self.assertGreater(f.expected_error, 0)
        # The layers are in ROS order (row 0 = south): the lava sits around the vent's cell.
        res = f.info.resolution
        col = int((CRATER[0] - f.info.origin.position.x) / res)
        row = int((CRATER[1] - f.info.origin.position.y) / res)
        near = [f.max_thickness[r * f.info.width + c] for r in range(row - 3, row + 4) for c in range(col - 3, col + 4)]
        self.assertGreater(max(near), 0.1, 'no lava near the vent: row order flipped?')
        volume = sum(v for v in f.thickness if not math.isnan(v)) * res * res
        self.assertLess(relative(volume, f.resident_volume), 1e-3, 'thickness layer volume != resident volume')
        wet = [a for a in f.arrival_time if not math.isnan(a)]
        self.assertTrue(wet and min(wet) >= 0 and max(wet) <= self.horizon + 1e-3)
        self.assertIn(1.0, f.inundation_probability)
        occ = h.wait(lambda: h.inundation if h.inundation is not None and 100 in h.inundation.data else None, 20,
                     'a latched inundation grid with inundated cells')
        self.assertEqual(len(occ.data), cells)

    def test_2_run_forecast_service(self):
        h = self.h
        rospy.wait_for_service(NODE + '/run_forecast', timeout=30)
        n = h.count()
        res = rospy.ServiceProxy(NODE + '/run_forecast', Trigger)()
        self.assertTrue(res.success, res.message)
        f = h.forecast_after(n, what='a forecast after ~run_forecast')
        self.assertLess(relative(f.erupted_volume, RATE * self.horizon), 1e-6)
        self.assertLess(budget_error(f), 1e-9)

    def test_3_reset(self):
        h = self.h
        n = h.count()
        res = rospy.ServiceProxy(NODE + '/reset', Trigger)()
        self.assertTrue(res.success, res.message)
        f = h.forecast_after(n, lambda f: f.erupted_volume == 0, what='an empty forecast after ~reset')
        self.assertEqual(f.resident_volume, 0.0)
        self.assertEqual(f.particles, 0)
        # And the node still serves new vents, here one sent in the CRS's frame (through the node's own tf).
        n = h.count()
        h.vent('crater_floor', CRATER_UTM, 0.5 * RATE, frame='utm')
        f = h.forecast_after(n, lambda f: f.erupted_volume > 0)
        self.assertLess(relative(f.erupted_volume, 0.5 * RATE * self.horizon), 1e-6)
        self.assertAlmostEqual(f.vent_positions[0].x, CRATER[0], places=6)  # published in the map frame
        self.assertAlmostEqual(f.vent_positions[0].y, CRATER[1], places=6)


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'nominal', Nominal)
