#!/usr/bin/python3
"""A flood of 1000 vent observations in one second (alternating rates on one vent id, some bad ones): the node
drops the excess (~max_vent_rate) with a warning, keeps forecasting, answers its services within seconds, and
never forecasts a state that no accepted observation described; the last accepted rate holds afterwards."""
import math
import time

import rospy
import rostest

from lava_test_support import CRATER, FLANK, NODE, FloodSender, NodeTest, budget_error, relative

N = 1000
RATES = (20.0, 30.0)   # alternating on vent 'flood'
BASE = 10.0            # vent 'steady', opened before the flood
FINAL = 25.0


class Flood(NodeTest):

    def total(self, rate):
        return rate * self.horizon

    def test_flood(self):
        h = self.h
        n = h.count()
        h.vent('steady', FLANK, BASE)
        h.forecast_after(n, lambda f: relative(f.erupted_volume, self.total(BASE)) < 1e-6, what='the first forecast')

        msgs = []
        for i in range(N):
            if i % 100 == 37:
                m = h.vent('flood', CRATER, float('nan'), publish=False)   # bad rate
            elif i % 100 == 73:
                m = h.vent('flood', (0.0, 0.0), RATES[0], publish=False)   # off the map
            else:
                m = h.vent('flood', CRATER, RATES[i % 2], publish=False)
            msgs.append(m)
        with FloodSender('vents', msgs, 1.0) as sender:
            dropped0 = h.diag_int('vent observations dropped (flood)')
            n = h.count()
            sender.start()
            time.sleep(0.5)
            res, took = h.service('run_forecast')   # in the middle of the flood
            self.assertTrue(res.success, res.message)
            self.assertLess(took, 3.0, '~run_forecast took %.2f s during the flood' % took)
            seconds = sender.finish()  # [s] it took to send the flood
        # The sender shares two cores with the node and the harness, so the flood may take longer than its second.
        # The gate admits at most its rate * (1 + seconds) of it; the flood must outrun that by far for its drops to
        # show, and at least half of the excess is dropped (subscriber queues may lose some before the gate counts
        # them).
        gate = rospy.get_param(NODE + '/max_vent_rate')  # [1/s], a token bucket with bursts of as many
        admitted = gate * (1.0 + seconds)
        self.assertLess(admitted, 0.75 * N, 'the flood took %.2f s to send: no flood for a gate of %g/s'
                        % (seconds, gate))
        must_drop = int((N - admitted) / 2)

        # Forecasts still come; each describes a state of accepted observations only.
        allowed = [self.total(BASE + r) for r in (0.0,) + RATES]
        h.forecast_after(n, what='a forecast after the flood began', timeout=30)
        res, took = h.service('run_forecast')   # right after the flood
        self.assertTrue(res.success, res.message)
        self.assertLess(took, 3.0, '~run_forecast took %.2f s after the flood' % took)
        h.wait(lambda: h.diag_int('vent observations dropped (flood)') > dropped0 + must_drop, 10,
               'more than %d of the flood (sent in %.2f s) dropped (diagnostics)' % (must_drop, seconds))
        self.assertIn('flood', h.diag.get('last rejection', ''))
        time.sleep(1.5)  # the token bucket refills
        with h.lock:
            during = list(h.forecasts[n:])
        self.assertTrue(during)
        for f in during:
            self.assertTrue(any(relative(f.erupted_volume, a) < 1e-6 for a in allowed),
                            'forecast of %r m3: no accepted state gives that (allowed %r)' % (f.erupted_volume, allowed))
            self.assertLess(budget_error(f), 1e-9)

        # The last accepted rate holds: a final observation after the flood.
        n = h.count()
        h.vent('flood', CRATER, FINAL)
        f = h.forecast_after(n, lambda f: relative(f.erupted_volume, self.total(BASE + FINAL)) < 1e-6, timeout=30,
                             what='a forecast with the last accepted rate')
        self.assertLess(budget_error(f), 1e-9)
        self.assertFalse(math.isnan(f.resident_volume))


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'flood', Flood)
