#!/usr/bin/python3
"""A terrain patch changes the forecast where it lies and nowhere else.

With the clock frozen, every forecast forks the same nowcast (the vent's opening instant), and the CPU solver
on one thread is deterministic: a patch far from the flow must leave the forecast layers bit for bit as they
were, and a patch under the flow near the vent must change them (with the same, closed volume budget).
"""
import copy
import math

import rospy
import rostest

from lava_test_support import CRATER, NodeTest, budget_error, relative

RATE = 50.0
RAISE = 50.0  # [m]


def same(a, b):
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y)) for x, y in zip(a, b))


def changed_cells(a, b):
    return [i for i, (x, y) in enumerate(zip(a, b)) if not (x == y or (math.isnan(x) and math.isnan(y)))]


class TerrainPatch(NodeTest):

    def patch(self, base, col0, row0, size):
        """A size x size TerrainMap over cells [col0, col0 + size) x [row0, row0 + size) (ROS order) of `base`,
        raised by RAISE."""
        w, res = base.info.width, base.info.resolution
        p = copy.deepcopy(base)
        p.header.stamp = rospy.Time.from_sec(self.h.sim_t)
        p.info.width = p.info.height = size
        p.info.origin.position.x = base.info.origin.position.x + col0 * res
        p.info.origin.position.y = base.info.origin.position.y + row0 * res
        p.elevation = [base.elevation[(row0 + r) * w + col0 + c] + RAISE for r in range(size) for c in range(size)]
        return p

    def send_patch(self, p, what):
        h = self.h
        seen, n = h.terrain_count, h.count()
        h.terrain_pub.publish(p)
        h.wait(lambda: h.terrain_count > seen, 20, 'terrain_map after ' + what)
        f = h.forecast_after(n, lambda f: f.erupted_volume > 0, what='a forecast after ' + what)
        self.assertAlmostEqual(f.header.stamp.to_sec(), h.sim_t, places=6)  # same frozen instant
        self.assertLess(relative(f.erupted_volume, RATE * self.horizon), 1e-6, what)
        self.assertLess(budget_error(f), 1e-9, what)
        return f

    def test_patch_locality(self):
        h = self.h
        base = copy.deepcopy(h.terrain)
        w, hgt, res = base.info.width, base.info.height, base.info.resolution
        n = h.count()
        h.vent('crater_floor', CRATER, RATE)
        a = h.forecast_after(n, lambda f: f.erupted_volume > 0, what='the first forecast')
        wet = [i for i, v in enumerate(a.max_thickness) if v > 0]
        self.assertTrue(wet)

        # Far from the flow: the north-east corner of the DEM (kilometres from any lava).
        far = self.patch(base, w - 20, hgt - 20, 20)
        vc = int((CRATER[0] - base.info.origin.position.x) / res)
        vr = int((CRATER[1] - base.info.origin.position.y) / res)
        self.assertGreater(min(abs(i % w - (w - 20)) + abs(i // w - (hgt - 20)) for i in wet), 30)
        b = self.send_patch(far, 'a far patch')
        self.assertAlmostEqual(h.terrain.elevation[(hgt - 1) * w + w - 1], base.elevation[(hgt - 1) * w + w - 1] + RAISE,
                               places=2)
        for layer in ('thickness', 'max_thickness', 'arrival_time'):
            self.assertTrue(same(getattr(a, layer), getattr(b, layer)),
                            '%s changed by a patch far from the flow (%d cells)' %
                            (layer, len(changed_cells(getattr(a, layer), getattr(b, layer)))))
        self.assertEqual(a.particles, b.particles)

        # Under the flow, around the vent: the forecast changes.
        near = self.patch(h.terrain, vc - 3, vr - 3, 7)
        c = self.send_patch(near, 'a patch under the flow')
        self.assertAlmostEqual(h.terrain.elevation[vr * w + vc], base.elevation[vr * w + vc] + RAISE, places=2)
        diff = changed_cells(b.thickness, c.thickness)
        self.assertTrue(diff, 'a patch under the flow left the thickness unchanged')
        # ... and only where lava reaches: every changed cell is wet in one of the two forecasts.
        for i in diff:
            self.assertTrue(b.max_thickness[i] > 0 or c.max_thickness[i] > 0, 'cell %d changed but is dry' % i)


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'terrain_patch', TerrainPatch)
