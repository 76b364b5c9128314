#!/usr/bin/python3
"""A recorded bag replayed with `rosbag play --clock` drives the node on the bag's own time.

data/bags/st_helens_demo.bag holds what the demo's observer sent (data/bags/README.md): four vent observations
and the crater survey over 36 s. The test reads the bag and, with the node up on sim time and no /clock yet (as a
user starts a replay), runs `rosbag play --clock` on it; rosbag publishes the bag's first message before its
first clock, which the node waits for. Every forecast must be stamped within the bag's time (from its first
message's stamp to its end: the node takes an observation from its stamp, just before it was recorded), carry
a set of vents (ids and rates) the bag's observations had at some point, each where the bag put it, the first one the first set,
the last one the final set
(the flank vent alone: every observation was applied, the stop included), and inundate a positive area; the
crater survey must reach terrain_map.
"""
import math
import os
import subprocess
import unittest

import rosbag
import rospy
import rostest

from lava_test_support import CRATER, FLANK, NODE, Harness, local

TOL = 1e-6


def vent_states(bag):
    """The vents after each observation in the bag: [frozenset of (id, rate)], in order, and where each vent is in
    the node's local map frame ({id: (x, y)}). The bag is in 'utm' (the DEM's CRS) and gives the flank vent by
    latitude/longitude, the GPS fix of FLANK_UTM in the scenario."""
    vents, states, where = {}, [], {}
    for _, m, _ in bag.read_messages(topics=['/vents']):
        if m.active:
            vents[m.vent_id] = (m.vent_id, round(m.effusion_rate, 6))
            if m.geographic:
                where[m.vent_id] = FLANK
            else:
                assert m.header.frame_id == 'utm', m.header.frame_id
                where[m.vent_id] = local((m.position.x, m.position.y))
        else:
            vents.pop(m.vent_id, None)
        states.append(frozenset(vents.values()))
    return states, where


def forecast_vents(f):
    return frozenset((i, round(r, 6)) for i, r in zip(f.vent_ids, f.vent_rates))


def inundated_area(f):
    """[m2]: cells whose max thickness reached the forecast's threshold."""
    wet = sum(1 for h in f.max_thickness if not math.isnan(h) and h >= f.arrival_threshold)
    return wet * f.info.resolution ** 2


class BagReplay(unittest.TestCase):
    def test_bag_replay(self):
        h = Harness('test_bag_replay', sim_clock=False)
        self.assertTrue(rospy.get_param('/use_sim_time'))
        self.assertEqual(rospy.get_param(NODE + '/forecast_period'), 0, 'only the bag may start forecasts')
        path = rospy.get_param('~bag')
        bag = rosbag.Bag(path)
        start, end = bag.get_start_time(), bag.get_end_time()
        # A message is recorded just after its stamp: the bag's time runs from its first stamp to its end.
        first = min([start] + [m.header.stamp.to_sec() for _, m, _ in bag.read_messages()])
        self.assertGreater(first, start - 1.0)
        topics = bag.get_type_and_topic_info().topics
        self.assertEqual(sorted(topics), ['/terrain', '/vents'])
        states, where = vent_states(bag)
        ids = {v[0] for s in states for v in s}
        self.assertEqual(ids, {'crater_floor', 'north_flank'})
        base = h.terrain

        # As a user replays a bag: the node is up on sim time, its clock not started, when rosbag play begins.
        h.wait(lambda: h.diag_stamp >= 0, 10, "the node's diagnostics")
        self.assertEqual(h.diag_stamp, 0.0, 'the node has a clock before the bag')
        log_path = os.path.join(os.environ.get('ROS_HOME', os.path.expanduser('~/.ros')), 'test_bag_replay_play.log')
        with open(log_path, 'w') as log:
            play = subprocess.Popen(['rosbag', 'play', '--clock', path], stdin=subprocess.DEVNULL, stdout=log,
                                    stderr=subprocess.STDOUT)
            try:
                rc = play.wait(timeout=(end - start) + 60)
            finally:
                if play.poll() is None:
                    play.kill()
        self.assertEqual(rc, 0, 'rosbag play failed; see ' + log_path)

        final = states[-1]
        self.assertEqual({v[0] for v in final}, {'north_flank'})
        last = h.forecast_after(0, lambda f: forecast_vents(f) == final, timeout=60,
                                what='a forecast with the bag\'s last vents (the crater vent stopped)')
        with h.lock:
            forecasts = list(h.forecasts)
        self.assertGreaterEqual(len(forecasts), 3)
        # The first observation starts a forecast at once, 12 s before the next: one with the first vent alone
        # (a node that refused the bag's first message, which comes before its clock, would start with the next).
        self.assertEqual(forecast_vents(forecasts[0]), states[0], 'the bag\'s first observation is missing')
        seen = set()
        for f in forecasts:
            t = f.header.stamp.to_sec()
            self.assertTrue(first - TOL <= t <= end + TOL,
                            'forecast stamped %.4f, outside the bag (%.4f .. %.4f)' % (t, first, end))
            vents = forecast_vents(f)
            self.assertIn(vents, states, 'a forecast with vents the bag never had: %s' % sorted(vents))
            seen |= {v[0] for v in vents}
            for i, p in zip(f.vent_ids, f.vent_positions):  # the latitude/longitude to a GPS fix's metre
                tol = 1.0 if i == 'north_flank' else 1e-3
                self.assertLess(math.hypot(p.x - where[i][0], p.y - where[i][1]), tol, (i, p.x, p.y, where[i]))
            self.assertGreater(inundated_area(f), 0.0, 'a forecast at %.3f inundates nothing' % t)
        self.assertEqual(seen, ids, 'some vent of the bag never reached a forecast')
        self.assertGreaterEqual(last.header.stamp.to_sec(), end - 1.0, 'the last forecast is not the bag\'s end')

        # The crater survey of the bag reaches terrain_map: the vent cell from 1872 m (1980) to 2161 m (2007).
        w, res = base.info.width, base.info.resolution
        cell = (int((CRATER[1] - base.info.origin.position.y) / res) * w +
                int((CRATER[0] - base.info.origin.position.x) / res))
        with h.lock:
            after = h.terrain.elevation[cell]
        self.assertLess(base.elevation[cell], 1900.0)
        self.assertGreater(after, 2100.0, 'the bag\'s terrain survey did not reach terrain_map')


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'bag_replay', BagReplay)
