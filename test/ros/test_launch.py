#!/usr/bin/python3
"""The launch files start and serve (run by launch_forecast.test and launch_demo.test).

forecast: the node of launch/forecast.launch (on a frozen /clock) answers a vent with a forecast of
  rate x horizon.
demo: launch/demo.launch's observer replays config/scenarios/st_helens.yaml on wall time: forecasts with
  lava come, the crater survey patch reaches terrain_map, and a forecast follows the last observation
  (the first vent stopped: the flank vent's rate alone keeps erupting).
"""
import sys
import unittest

import rospy
import rostest
import yaml
from lava_forecast.msg import VentObservation

from lava_test_support import CRATER, NODE, Harness, budget_error, relative

MODE = [a for a in sys.argv[1:] if not a.startswith('_') and not a.startswith('--')][0]


class ForecastLaunch(unittest.TestCase):
    def test_forecast_launch(self):
        h = Harness('test_launch_forecast')
        horizon = rospy.get_param(NODE + '/horizon')
        self.assertEqual(rospy.get_param(NODE + '/backend'), 'cpu')
        n = h.count()
        h.vent('crater_floor', CRATER, 40.0)
        f = h.forecast_after(n, lambda f: f.erupted_volume > 0, what='the first forecast', timeout=60)
        self.assertLess(relative(f.erupted_volume, 40.0 * horizon), 1e-6)
        self.assertLess(budget_error(f), 1e-9)


class DemoLaunch(unittest.TestCase):
    def test_demo_launch(self):
        h = Harness('test_launch_demo', sim_clock=False)
        base = h.terrain
        scenario = rospy.get_param('/vent_observer/scenario')
        scale = float(rospy.get_param('/vent_observer/time_scale'))
        with open(scenario) as fh:
            obs = yaml.safe_load(fh)['observations']
        patch = [o for o in obs if 'terrain_patch' in o]
        self.assertTrue(patch, 'the scenario has no terrain survey')
        t_end = max(float(o['t']) for o in obs) / scale
        f = h.forecast_after(0, lambda f: f.erupted_volume > 0, what='a forecast with lava', timeout=60)
        self.assertLess(budget_error(f), 1e-9)

        # The crater survey (the bundled ESRI grid) replaces the 1980 crater floor: 1872 m at the vent then,
        # 2161 m in the 2007 survey (the 1980-86 dome).
        w, res = base.info.width, base.info.resolution
        col = int((CRATER[0] - base.info.origin.position.x) / res)
        row = int((CRATER[1] - base.info.origin.position.y) / res)
        before = base.elevation[row * w + col]
        t = h.wait(lambda: h.terrain if abs(h.terrain.elevation[row * w + col] - before) > 100 else None,
                   t_end + 60, 'the crater survey in terrain_map')
        self.assertEqual((t.info.width, t.info.height), (base.info.width, base.info.height))

        # After the last observation (the crater vent stops; the latched message reaches us in any case), a
        # forecast stamped at or after it, in which the flank vent alone erupts from then on.
        last = [o for o in obs if 'vent_id' in o][-1]
        self.assertFalse(last.get('active', True))
        flank = [float(o['rate']) for o in obs if o.get('vent_id') == 'north_flank'][-1]
        horizon = rospy.get_param(NODE + '/horizon')
        stopped = []
        rospy.Subscriber('vents', VentObservation,
                         lambda m: stopped.append(m.header.stamp) if m.vent_id == last['vent_id'] and not m.active
                         else None)
        h.wait(lambda: stopped, t_end + 60, 'the last observation')
        f = h.forecast_after(0, lambda f: f.header.stamp >= stopped[0], timeout=90,
                             what='a forecast after the last observation')
        self.assertGreater(f.erupted_volume, flank * horizon)  # lava erupted so far + the flank vent's future lava
        self.assertLess(budget_error(f), 1e-9)
        self.assertGreaterEqual(h.count(), 3)


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'launch_' + MODE, {'forecast': ForecastLaunch, 'demo': DemoLaunch}[MODE])
