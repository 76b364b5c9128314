#!/usr/bin/python3
"""forecast_node with ~thermal/enabled: the vent's observed temperature, the thermal layers of FlowForecast, the
temperature field of the particle cloud, solidified lava in the budget, and a vent colder than the air rejected."""
import math

import rospy
import rostest
from sensor_msgs import point_cloud2
from sensor_msgs.msg import PointCloud2

from lava_test_support import CRATER, NodeTest, budget_error

VENT = 'rejected vent observations'
T_VENT = 1400.0   # [K], what the test's vents report
AMBIENT = 300.0   # [K], the node's default ~thermal/cooling/ambient


class ThermalNode(NodeTest):

    def test_1_thermal_layers_cloud_and_budget(self):
        h = self.h
        clouds = []
        sub = rospy.Subscriber('particles', PointCloud2, clouds.append, queue_size=2)
        h.wait(lambda: sub.get_num_connections() > 0, 10, 'the node publishing particles')
        n = h.count()
        h.vent('crater_floor', CRATER, 50.0, temperature=T_VENT)
        f = h.forecast_after(n, lambda f: f.erupted_volume > 0, what='a thermal forecast')
        cells = f.info.width * f.info.height
        self.assertEqual(len(f.surface_temperature), cells)
        self.assertEqual(len(f.solidified_thickness), cells)
        hot = [t for t in f.surface_temperature if not math.isnan(t)]
        self.assertTrue(hot, 'no lava in the surface temperature layer')
        self.assertLessEqual(max(hot), T_VENT + 1e-3, 'hotter than the vent')
        self.assertGreater(min(hot), AMBIENT)
        self.assertLess(min(hot), T_VENT - 1.0, 'the lava did not cool')  # the vent's own cell is still fresh
        self.assertGreater(f.solidified_volume, 0.0, 'nothing solidified')
        rock = sum(t for t in f.solidified_thickness if not math.isnan(t)) * f.info.resolution ** 2
        self.assertLess(abs(rock - f.solidified_volume), 1e-3 * f.solidified_volume + 1e-6,
                        'solidified layer %g m3, budget %g m3' % (rock, f.solidified_volume))
        self.assertLess(budget_error(f), 1e-9, 'erupted != resident + outflow + solidified')
        cloud = h.wait(lambda: clouds[-1] if clouds else None, 30, 'a particle cloud')
        self.assertIn('temperature', [fd.name for fd in cloud.fields])
        temps = [p[0] for p in point_cloud2.read_points(cloud, field_names=('temperature',))]
        self.assertTrue(temps)
        self.assertLessEqual(max(temps), T_VENT + 1e-3)
        self.assertGreaterEqual(min(temps), AMBIENT)

    def test_2_vent_colder_than_the_air_is_rejected(self):
        h = self.h
        before = h.diag_int(VENT)
        h.vent('cold', CRATER, 10.0, temperature=250.0)
        h.wait_rejected(VENT, before)


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'thermal_node', ThermalNode)
