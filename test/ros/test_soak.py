#!/usr/bin/python3
"""Soak of forecast_node under sim time: a scripted eruption for ~sim_hours simulated hours.

- The frozen /clock steps ahead ~speed simulated seconds per wall second.
- The crater vent's rate is updated at 10 Hz, wall time: 20 m3/s +- 20%, stamped with the sim clock.
- Every simulated hour, a 10 x 10-cell terrain patch lands away from the flow.
- Every simulated 20 min, a burst of 50 malformed messages arrives: NaN and negative rates, vents off the map, an
  unknown frame, a terrain map whose elevation array has the wrong length.

What is checked: every forecast's volume balance (erupted = resident + outflow to 1e-9), that forecasts keep
coming, that every malformed message is rejected, and that the node's resident memory does not grow. Memory in
the last quarter of the run must stay within 10% + 15 MB of the second quarter's (the first is warm-up).
It writes one CSV row per simulated 10 min to $ROS_HOME/test_artefacts/soak/soak.csv: sim time, wall time,
node RSS, forecasts, their latency and lead (how far the newest forecast still reaches beyond now), the
node's status line and the worst budget error so far.
"""
import copy
import csv
import math
import os
import time
import xmlrpc.client

import rosgraph
import rospy
import rostest

from lava_test_support import CRATER, NODE, SIM_T, NodeTest


def node_rss_mb():
    master = rosgraph.Master('/soak')
    pid = xmlrpc.client.ServerProxy(master.lookupNode(NODE)).getPid('/soak')[2]
    with open('/proc/%d/status' % pid) as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError('no VmRSS for pid %d' % pid)


class Soak(NodeTest):
    KEEP_FORECASTS = False  # thousands of forecasts over a long soak: only their count and worst budget

    def test_soak(self):
        h = self.h
        hours = float(rospy.get_param('~sim_hours', 1.0))
        speed = float(rospy.get_param('~speed', 60.0))
        home = os.environ.get('ROS_HOME', os.path.expanduser('~/.ros'))
        out = os.path.join(home, 'test_artefacts', 'soak')
        os.makedirs(out, exist_ok=True)
        base = copy.deepcopy(h.terrain)
        w, res = base.info.width, base.info.resolution

        rows, worst, bad_sent, good_sent, n0 = [], 0.0, 0, 0, h.count()
        rejected0 = h.diag_int('rejected inputs')
        accepted0 = h.diag_int('accepted vent observations') + h.diag_int('accepted terrain maps')
        dropped0 = h.diag_int('vent observations dropped (flood)') + h.diag_int('terrain maps dropped (flood)')
        t_end = SIM_T + hours * 3600.0
        wall0 = time.time()
        next_patch, next_burst, next_row = SIM_T + 3600.0, SIM_T + 1200.0, SIM_T
        k = 0
        while h.sim_t < t_end:
            # Clock steps of speed/20 s; a stamp may reach the node before the /clock messages that make it
            # current (soak.test widens ~max_future_stamp for that).
            time.sleep(0.05)
            seen = h.sim_t
            h.sim_t += 0.05 * speed
            k += 1
            if k % 2:
                continue
            h.vent('crater', CRATER, 20.0 * (1.0 + 0.2 * math.sin(0.05 * k)), stamp=seen)
            good_sent += 1
            if h.sim_t >= next_patch:   # raise a 10 x 10 patch 1 m, away from the flow (the map's south-west)
                next_patch += 3600.0
                p = copy.deepcopy(base)
                p.header.stamp = rospy.Time.from_sec(seen)
                p.info.width = p.info.height = 10
                p.elevation = [base.elevation[r * w + c] + 1.0 for r in range(10) for c in range(10)]
                h.terrain_pub.publish(p)
                good_sent += 1
            if h.sim_t >= next_burst:
                next_burst += 1200.0
                for i in range(50):
                    kind = i % 5
                    if kind == 0:
                        h.vent('bad', CRATER, float('nan'), stamp=seen)
                    elif kind == 1:
                        h.vent('bad', CRATER, -5.0, stamp=seen)
                    elif kind == 2:
                        h.vent('bad', (0.0, 0.0), 5.0, stamp=seen)
                    elif kind == 3:
                        h.vent('bad', CRATER, 5.0, frame='no_such_frame', stamp=seen)
                    else:
                        p = copy.deepcopy(base)
                        p.header.stamp = rospy.Time.from_sec(seen)
                        p.elevation = p.elevation[:-1]
                        h.terrain_pub.publish(p)
                    bad_sent += 1
            with h.lock:
                worst = h.worst_budget_error  # from the node's first forecast on, the harness's set-up included
                served = h.forecast_count - n0
            self.assertLess(worst, 1e-9, 'a forecast lost volume (relative budget error %g)' % worst)
            if h.sim_t >= next_row:
                next_row += 600.0
                rows.append({'sim_h': round((h.sim_t - SIM_T) / 3600.0, 3), 'wall_s': round(time.time() - wall0, 1),
                             'rss_mb': round(node_rss_mb(), 1), 'forecasts': served,
                             'latency_s': h.diag.get('latency [s]', ''), 'lead_s': h.diag.get('forecast lead [s]', ''),
                             'status': h.diag.get('_message', ''), 'worst_budget_error': worst})
        with open(os.path.join(out, 'soak.csv'), 'w') as f:
            wr = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            wr.writeheader()
            wr.writerows(rows)
        for r in rows:
            rospy.loginfo('soak: %s', r)

        # Six forecasts in every simulated hour, not in all: a node that falls behind for hours must fail.
        def served_at(hour):
            return next((r['forecasts'] for r in rows if r['sim_h'] >= hour - 1e-6), served)
        for k in range(1, int(math.floor(hours + 1e-6)) + 1):
            self.assertGreaterEqual(served_at(k) - served_at(k - 1), 6,
                                    'fewer than 6 forecasts in simulated hour %d (%d in all; diagnostics: %s)'
                                    % (k, served, h.diag.get('_message', '')))
        time.sleep(2)  # the last diagnostics
        rejected = h.diag_int('rejected inputs') - rejected0
        accepted = h.diag_int('accepted vent observations') + h.diag_int('accepted terrain maps') - accepted0
        dropped = (h.diag_int('vent observations dropped (flood)') + h.diag_int('terrain maps dropped (flood)')
                   - dropped0)
        rospy.loginfo('soak: %d forecasts; sent %d good and %d malformed inputs: %d accepted, %d rejected, %d '
                      'dropped (flood)', served, good_sent, bad_sent, accepted, rejected, dropped)
        self.assertLessEqual(rejected, bad_sent, 'good inputs were rejected (see the node log)')
        self.assertGreaterEqual(rejected + dropped, bad_sent, 'malformed inputs were neither rejected nor dropped')
        self.assertGreaterEqual(accepted + dropped, good_sent, 'good inputs went missing')
        q = max(1, len(rows) // 4)
        warm = sum(r['rss_mb'] for r in rows[q:2 * q]) / q
        last = sum(r['rss_mb'] for r in rows[-q:]) / q
        self.assertLess(last, 1.1 * warm + 15.0, 'node memory grew from %.1f MB to %.1f MB' % (warm, last))


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'soak', Soak)
