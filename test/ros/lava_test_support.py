"""Shared harness of the forecast_node rostests: a frozen /clock, publishers, and waits on wall time.

The .test files set /use_sim_time, and the harness publishes a constant /clock at SIM_T: every forecast then
starts at SIM_T and its erupted volume is exactly (sum of rates) x horizon. set_clock() moves the frozen clock.

Positions are in the node's local map frame ('map': the DEM's NAD27 / UTM 10N coordinates less MAP_ORIGIN, the
DEM's south-west corner); the *_UTM twins are the same points in the CRS's own frame ('utm', ~crs_frame).
"""
import io
import math
import os
import pickle
import subprocess
import sys
import threading
import time
import unittest

import roslib.message
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from lava_forecast.msg import FlowForecast, TerrainMap, VentObservation
from nav_msgs.msg import OccupancyGrid
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

SIM_T = 1000.0
MAP_ORIGIN = (557955.0, 5108085.0)  # the bundled DEM's south-west corner: 'map' (0, 0) in 'utm'
CRATER_UTM = (562650.0, 5116370.0)  # crater floor of the bundled Mount St Helens DEM
FLANK_UTM = (562500.0, 5117400.0)


def local(utm):
    """A point of the CRS ('utm') in the map frame ('map')."""
    return (utm[0] - MAP_ORIGIN[0], utm[1] - MAP_ORIGIN[1])


CRATER = local(CRATER_UTM)  # (4695, 8285)
FLANK = local(FLANK_UTM)
NODE = '/forecast_node'


class Harness(object):
    def __init__(self, name, sim_clock=True, keep_forecasts=True):
        """sim_clock=False: no /clock (for launch files run on wall time). keep_forecasts=False: of the forecasts,
        keep only their count, the latest and the worst budget error (a long soak receives thousands of
        forecasts of a few MB each: kept, they filled 24 GB in 3.7 simulated hours at 10x)."""
        rospy.init_node(name, anonymous=True)
        self.lock = threading.Lock()
        self.keep_forecasts = keep_forecasts
        self.forecasts = []
        self.forecast_count = 0
        self.latest = None
        self.worst_budget_error = 0.0
        self.terrain = None
        self.terrain_count = 0
        self.inundation = None
        self.diag = {}
        self.diag_stamp = -1.0
        self.tf_static = {}  # (parent, child) -> geometry_msgs/Transform, from /tf_static
        self.sim_t = SIM_T
        self.clock_pub = rospy.Publisher('/clock', Clock, queue_size=1)
        self._stop = False
        if sim_clock:
            self._clock = threading.Thread(target=self._tick)
            self._clock.daemon = True
            self._clock.start()
        self.vent_pub = rospy.Publisher('vents', VentObservation, queue_size=20)
        self.terrain_pub = rospy.Publisher('terrain', TerrainMap, queue_size=2)
        rospy.Subscriber('forecast', FlowForecast, self._on_forecast, queue_size=20)
        rospy.Subscriber('terrain_map', TerrainMap, self._on_terrain, queue_size=2)
        rospy.Subscriber('inundation', OccupancyGrid, self._on_inundation, queue_size=2)
        rospy.Subscriber('/diagnostics', DiagnosticArray, self._on_diag, queue_size=20)
        rospy.Subscriber('/tf_static', TFMessage, self._on_tf_static, queue_size=20)
        self.wait(lambda: self.vent_pub.get_num_connections() > 0 and self.terrain_pub.get_num_connections() > 0
                  and self.terrain is not None, 60, 'the forecast node to connect')
        if sim_clock:
            self.wait_node_clock()

    def _tick(self):
        msg = Clock()
        while not self._stop and not rospy.is_shutdown():
            msg.clock = rospy.Time.from_sec(self.sim_t)
            self.clock_pub.publish(msg)
            time.sleep(0.05)

    def wait_node_clock(self):
        """Waits until the forecast node's ROS time is the frozen clock: its diagnostics (1 Hz, stamped with
        its ros::Time::now()) show it."""
        self.wait(lambda: abs(self.diag_stamp - self.sim_t) < 1e-6, 20, "the node's clock at %g" % self.sim_t)

    def set_clock(self, t):
        """Freezes /clock at t [s] and waits until the forecast node's ROS time shows it."""
        self.sim_t = float(t)
        self.wait_node_clock()

    def _on_forecast(self, m):
        with self.lock:
            self.forecast_count += 1
            self.latest = m
            self.worst_budget_error = max(self.worst_budget_error, budget_error(m))
            if self.keep_forecasts:
                self.forecasts.append(m)

    def _on_terrain(self, m):
        with self.lock:
            self.terrain = m
            self.terrain_count += 1

    def _on_inundation(self, m):
        with self.lock:
            self.inundation = m

    def _on_tf_static(self, m):
        with self.lock:
            for t in m.transforms:
                self.tf_static[(t.header.frame_id, t.child_frame_id)] = t.transform

    def map_frame(self, parent='utm', child='map', timeout=10):
        """The node's static transform parent -> child (its map frame's origin in the CRS's frame)."""
        def get():
            with self.lock:
                return self.tf_static.get((parent, child))
        return self.wait(get, timeout, 'the static transform %s -> %s on /tf_static' % (parent, child))

    def _on_diag(self, arr):
        with self.lock:
            self.diag_stamp = arr.header.stamp.to_sec()
        for st in arr.status:
            if st.name.startswith('forecast_node'):
                with self.lock:
                    self.diag = {kv.key: kv.value for kv in st.values}
                    self.diag['_message'] = st.message
                    self.diag['_level'] = st.level

    @staticmethod
    def wait(pred, timeout, what):
        t_end = time.time() + timeout
        while time.time() < t_end and not rospy.is_shutdown():
            r = pred()
            if r:
                return r
            time.sleep(0.05)
        raise AssertionError('timed out after %g s waiting for %s' % (timeout, what))

    def count(self):
        with self.lock:
            return self.forecast_count

    def forecast_after(self, n, pred=lambda f: True, timeout=120, what='a forecast'):
        """The first forecast with index >= n that satisfies pred."""
        def find():
            with self.lock:
                for f in self.forecasts[n:]:
                    if pred(f):
                        return f
            return None
        return self.wait(find, timeout, what)

    def diag_int(self, key):
        with self.lock:
            return int(self.diag.get(key, '0'))

    def wait_rejected(self, key, before, timeout=20):
        return self.wait(lambda: self.diag_int(key) > before, timeout, 'diagnostics "%s" > %d' % (key, before))

    def vent(self, vent_id, xy, rate, active=True, frame='map', stamp=None, publish=True, temperature=1400.0):
        """Publishes (or, publish=False, returns) an observation stamped `stamp` [s] (default: the frozen clock)."""
        m = VentObservation()
        m.header.stamp = rospy.Time.from_sec(self.sim_t if stamp is None else stamp)
        m.header.frame_id = frame
        m.vent_id = vent_id
        m.position.x, m.position.y = xy
        m.effusion_rate = rate
        m.effusion_rate_stddev = 0.1 * abs(rate) if math.isfinite(rate) else 0.0
        m.temperature = temperature
        m.active = active
        if publish:
            self.vent_pub.publish(m)
        return m

    def service(self, name):
        """Calls the node's std_srvs/Trigger service ~name; returns (response, seconds it took)."""
        rospy.wait_for_service(NODE + '/' + name, timeout=30)
        t0 = time.time()
        res = rospy.ServiceProxy(NODE + '/' + name, Trigger)()
        return res, time.time() - t0

    def stop(self):
        self._stop = True


class FloodSender(object):
    """Publishes `msgs` on `topic` evenly over `seconds` from a process of its own: the harness decodes the node's
    forecasts of a few MB each, and on two cores its own interpreter sent a flood of 1000 messages in 3-5 s instead
    of one. Use: with FloodSender(...) as f: f.start(); ...; seconds = f.finish()."""

    def __init__(self, topic, msgs, seconds):
        self.proc = subprocess.Popen([sys.executable, os.path.abspath(__file__)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE)
        blobs = []
        for m in msgs:
            b = io.BytesIO()
            m.serialize(b)
            blobs.append(b.getvalue())
        pickle.dump((rospy.resolve_name(topic), msgs[0]._type, float(seconds), blobs), self.proc.stdin)
        self.proc.stdin.flush()
        if self.proc.stdout.readline().strip() != b'connected':
            self.__exit__()
            raise AssertionError('the flood sender did not connect to %s' % topic)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()

    def start(self):
        self.proc.stdin.write(b'go\n')
        self.proc.stdin.flush()

    def finish(self, timeout=30):
        """Waits for the flood to end; returns the seconds [s] it took to send."""
        seconds = float(self.proc.stdout.readline())
        if self.proc.wait(timeout=timeout) != 0:
            raise AssertionError('the flood sender failed')
        return seconds


def _send_flood():
    """FloodSender's process: reads (topic, type, seconds, serialized messages) from stdin, connects, says
    'connected', waits for 'go', publishes them evenly over `seconds` and writes how long that took."""
    topic, msg_type, seconds, blobs = pickle.load(sys.stdin.buffer)
    rospy.init_node('flood_sender', anonymous=True, disable_signals=True)
    cls = roslib.message.get_message_class(msg_type)
    msgs = [cls().deserialize(b) for b in blobs]
    pub = rospy.Publisher(topic, cls, queue_size=len(msgs))
    t_end = time.time() + 10
    while pub.get_num_connections() == 0 and time.time() < t_end:
        time.sleep(0.05)
    print('connected' if pub.get_num_connections() > 0 else 'no subscriber', flush=True)
    if sys.stdin.buffer.readline().strip() != b'go':
        return 1
    t0 = time.time()
    for i, m in enumerate(msgs):
        pub.publish(m)
        delay = t0 + (i + 1) * seconds / len(msgs) - time.time()
        if delay > 0:
            time.sleep(delay)
    print(time.time() - t0, flush=True)
    time.sleep(0.5)  # the last messages leave the publisher's queue before the process ends
    return 0


def relative(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def budget_error(f):
    return abs(f.erupted_volume - f.resident_volume - f.outflow_volume - f.solidified_volume) / \
        max(f.erupted_volume, 1e-300)


class NodeTest(unittest.TestCase):
    """Base of the rostests against forecast_node: one Harness for the class (named after the test module) and
    the node's ~horizon. KEEP_FORECASTS = False keeps only counts (Harness)."""
    KEEP_FORECASTS = True

    @classmethod
    def setUpClass(cls):
        cls.h = Harness('test_' + cls.__name__.lower(), keep_forecasts=cls.KEEP_FORECASTS)
        cls.horizon = rospy.get_param(NODE + '/horizon')


if __name__ == '__main__':
    sys.exit(_send_flood())
