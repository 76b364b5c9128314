#!/usr/bin/python3
"""The nowcast follows ROS time (/use_sim_time): forecasts are stamped with sim time, lava counts from each
observation's sim stamp, and ~forecast_period fires on sim time.

Erupted volume of a forecast stamped T with horizon H: sum over vents of rate x (T - opened + H).
"""

import rospy
import rostest

from lava_test_support import CRATER, FLANK, NODE, SIM_T, NodeTest, budget_error, relative

RATE_A, RATE_B = 20.0, 10.0


class SimTime(NodeTest):
    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.period = rospy.get_param(NODE + '/forecast_period')

    def expected(self, t, opened):
        return sum(rate * (t - t0 + self.horizon) for rate, t0 in opened)

    def forecast_at(self, n, t, volume, what):
        f = self.h.forecast_after(n, lambda f: abs(f.header.stamp.to_sec() - t) < 1e-6
                                  and relative(f.erupted_volume, volume) < 1e-3, what=what, timeout=60)
        self.assertLess(relative(f.erupted_volume, volume), 1e-6,
                        '%s: erupted %r, expected %r' % (what, f.erupted_volume, volume))
        self.assertLess(budget_error(f), 1e-9, what)
        return f

    def test_sim_time(self):
        h = self.h
        self.assertGreater(self.period, 150)
        n = h.count()
        h.vent('a', CRATER, RATE_A)  # stamped SIM_T
        opened = [(RATE_A, SIM_T)]
        self.forecast_at(n, SIM_T, self.expected(SIM_T, opened), 'a forecast at SIM_T')

        # 100 s later (less than forecast_period after the last forecast: no periodic one), a second vent
        # observed 60 s ago: its lava counts from SIM_T + 60, vent a's from SIM_T.
        t1 = SIM_T + 100.0
        h.set_clock(t1)
        n = h.count()
        h.vent('b', FLANK, RATE_B, stamp=SIM_T + 60.0)
        opened.append((RATE_B, SIM_T + 60.0))
        self.forecast_at(n, t1, self.expected(t1, opened), 'a forecast at SIM_T + 100 with a vent seen at + 60')

        # Sim time jumps past forecast_period: a periodic forecast, stamped at the new time, with nothing sent.
        t2 = SIM_T + 100.0 + 1.5 * self.period
        n = h.count()
        h.set_clock(t2)
        self.forecast_at(n, t2, self.expected(t2, opened), 'a periodic forecast at sim time %g' % t2)

        # ~run_forecast at the same instant: the same nowcast, the same volume.
        n = h.count()
        res, took = h.service('run_forecast')
        self.assertTrue(res.success, res.message)
        self.forecast_at(n, t2, self.expected(t2, opened), 'a forecast on ~run_forecast')


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'sim_time', SimTime)
