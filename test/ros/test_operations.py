#!/usr/bin/python3
"""Operating forecast_node: the forecast action gives feedback and a result and stops within a second when
cancelled; a vent observation preempts a periodic forecast; a live setting changes the next forecast's horizon
and keeps the nowcast; ~load_state restores a saved checkpoint and refuses a truncated one by name."""
import os
import shutil
import time

import actionlib
import dynamic_reconfigure.client
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

from lava_forecast.msg import RunForecastAction, RunForecastGoal
from lava_forecast.srv import LoadState
from lava_test_support import CRATER, FLANK, NODE, SIM_T, NodeTest, relative

RATE = 50.0


class Operations(NodeTest):

    @classmethod
    def setUpClass(cls):
        super(Operations, cls).setUpClass()
        cls.action = actionlib.SimpleActionClient(NODE + '/run_forecast_action', RunForecastAction)
        # Sim time stands still: wait on wall time.
        cls.h.wait(lambda: cls.action.wait_for_server(rospy.Duration(0.01)), 30, 'the forecast action server')
        cls.reconfigure = dynamic_reconfigure.client.Client(NODE, timeout=30)
        n = cls.h.count()
        cls.h.vent('crater_floor', CRATER, RATE)
        cls.h.forecast_after(n, lambda f: f.erupted_volume > 0, what='the first forecast with lava')

    def wait_state(self, states, timeout, what):
        # The status topic can announce the end of a goal before its result message arrives: wait for both.
        return self.h.wait(lambda: self.action.get_state() in states and self.action.get_result() is not None,
                           timeout, what)

    def test_1_action_gives_feedback_and_a_result(self):
        feedback = []
        goal = RunForecastGoal()
        goal.horizon = 1200.0
        goal.what_if_vents = [self.h.vent('what_if_flank', FLANK, 10.0, publish=False)]
        self.action.send_goal(goal, feedback_cb=feedback.append)
        self.wait_state([GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.REJECTED], 120, 'the goal to end')
        self.assertEqual(self.action.get_state(), GoalStatus.SUCCEEDED, self.action.get_goal_status_text())
        f = self.action.get_result().forecast
        self.assertAlmostEqual(f.horizon, 1200.0)
        self.assertEqual(sorted(f.vent_ids), ['crater_floor', 'what_if_flank'])
        # The clock is frozen at the eruption's start: both vents erupt over the whole horizon.
        self.assertLess(relative(f.erupted_volume, (RATE + 10.0) * 1200.0), 1e-6, f.erupted_volume)
        self.assertTrue(feedback, 'no feedback')
        self.assertGreater(feedback[-1].span, 0)
        self.assertGreater(feedback[-1].particles, 0)
        # The latched forecast is still the nowcast's own (the goal's is its result only).
        self.assertEqual(list(self.h.latest.vent_ids), ['crater_floor'])

    def test_2_cancel_stops_the_worker_within_a_second(self):
        h = self.h
        feedback = []
        goal = RunForecastGoal()
        goal.horizon = 7 * 86400.0  # a week: it runs until cancelled
        self.action.send_goal(goal, feedback_cb=feedback.append)
        h.wait(lambda: feedback, 60, 'feedback of the long goal')
        t0 = time.time()
        self.action.cancel_goal()
        self.wait_state([GoalStatus.PREEMPTED, GoalStatus.RECALLED, GoalStatus.ABORTED, GoalStatus.SUCCEEDED], 5,
                        'the cancelled goal to end')
        self.assertLess(time.time() - t0, 1.5, 'the worker took %.2f s to stop' % (time.time() - t0))
        self.assertEqual(self.action.get_state(), GoalStatus.PREEMPTED)
        # The worker is free: a forecast comes at once.
        n = h.count()
        h.service('run_forecast')
        h.forecast_after(n, timeout=30, what='a forecast after the cancel')

    def test_3_vent_preempts_a_periodic_forecast(self):
        h = self.h
        # Periodic forecasts of a week, every 5 s of ROS time: the clock moves 6 s and one starts.
        self.reconfigure.update_configuration({'horizon': 7 * 86400.0, 'forecast_period': 5.0})
        h.set_clock(SIM_T + 6.0)
        time.sleep(2.0)  # the periodic forecast is under way
        self.reconfigure.update_configuration({'horizon': 600.0, 'forecast_period': 0.0})
        n = h.count()
        t0 = time.time()
        h.vent('crater_floor', CRATER, 60.0)
        f = h.forecast_after(n, lambda f: list(f.vent_rates) == [60.0], timeout=30,
                             what="the new vent's forecast (the periodic one preempted)")
        self.assertLess(time.time() - t0, 30.0)
        self.assertAlmostEqual(f.horizon, 600.0)
        with h.lock:
            self.assertFalse([g for g in h.forecasts[n:] if g.horizon > 86400], 'the periodic forecast was published')

    def test_4_reconfigure_changes_the_horizon_and_keeps_the_nowcast(self):
        h = self.h
        n = h.count()
        h.service('run_forecast')
        f1 = h.forecast_after(n, what='a forecast of 600 s')
        self.reconfigure.update_configuration({'horizon': 1200.0})
        n = h.count()
        h.service('run_forecast')
        f2 = h.forecast_after(n, what='a forecast after the reconfigure')
        self.assertAlmostEqual(f1.horizon, 600.0)
        self.assertAlmostEqual(f2.horizon, 1200.0)
        # What the nowcast erupted before the forecasts' start (6 s at 50 m3/s) is in both: it was kept.
        before1 = f1.erupted_volume - 60.0 * f1.horizon
        before2 = f2.erupted_volume - 60.0 * f2.horizon
        self.assertLess(relative(before1, RATE * 6.0), 1e-6, before1)
        self.assertLess(relative(before2, before1), 1e-9, (before1, before2))
        self.reconfigure.update_configuration({'horizon': 600.0})

    def test_5_load_state_restores_and_refuses_a_truncated_file(self):
        h = self.h
        path = rospy.get_param(NODE + '/checkpoint_file')
        if os.path.exists(path):
            os.remove(path)
        res, _ = h.service('save_state')
        self.assertTrue(res.success, res.message)
        h.wait(lambda: os.path.exists(path), 30, 'the checkpoint file')
        time.sleep(0.5)
        good = path + '.good'
        shutil.copyfile(path, good)
        cut = path + '.truncated'
        with open(good, 'rb') as src, open(cut, 'wb') as dst:
            dst.write(src.read()[:1000])
        n = h.count()
        h.service('reset')
        h.forecast_after(n, lambda f: not f.vent_ids, what='the forecast after the reset')
        rospy.wait_for_service(NODE + '/load_state', timeout=30)
        load = rospy.ServiceProxy(NODE + '/load_state', LoadState)
        n = h.count()
        res = load(good)
        self.assertTrue(res.success, res.message)
        f = h.forecast_after(n, lambda f: list(f.vent_ids) == ['crater_floor'], what='the restored nowcast forecast')
        self.assertGreater(f.erupted_volume, 0)
        res = load(cut)
        self.assertFalse(res.success)
        self.assertIn(cut, res.message)
        self.assertIn('truncated', res.message)
        n = h.count()
        h.service('run_forecast')
        f = h.forecast_after(n, what='a forecast after the refusal')
        self.assertEqual(list(f.vent_ids), ['crater_floor'], 'the refused checkpoint changed the nowcast')
        for p in (good, cut):
            os.remove(p)


if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'operations', Operations)
