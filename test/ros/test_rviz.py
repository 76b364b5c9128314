#!/usr/bin/python3
"""rviz on Xvfb with config/rviz/forecast.rviz, judged from its pixels.

The shipped view looks straight down on the crater floor (Orbit, 4500 m above z = 1900 m, 45 degree field of
view). In its 1240 x 900 window, laid out by rviz 1.14 / Qt 5.15 on Debian 12, the 3-D panel's centre, where the
crater floor vent appears, is at about (794, 466) px of the 1280 x 1024 screen; the tolerances below allow for
the lava being beside the vent rather than on it.
"""
import glob
import os
import subprocess
import time

import rospkg
import rospy
import rostest
from PIL import Image, ImageChops

from lava_test_support import CRATER, SIM_T, NodeTest

VENT_PX = (794, 466)      # where the crater floor vent is drawn [px]
NEAR_PX = 160             # lava within this of the vent pixel counts as "where the flow is" [px]
PANEL = (364, 62, 1224, 870)  # the 3-D panel [px]: left, top, right, bottom


def lava_pixels(img):
    """Pixels of the lava palette (red-dominant; the terrain mesh is grey, the background dark grey)."""
    px = img.load()
    out = []
    x0, y0, x1, y1 = PANEL
    for y in range(y0, y1, 2):
        for x in range(x0, x1, 2):
            r, g, b = px[x, y]
            if r >= 120 and r > g + 40 and b < 130:
                out.append((x, y))
    return out


def free_display():
    for d in range(91, 140):
        if not os.path.exists('/tmp/.X%d-lock' % d) and not os.path.exists('/tmp/.X11-unix/X%d' % d):
            return d
    raise RuntimeError('no free X display number in :91..:139')


class Rviz(NodeTest):

    @classmethod
    def setUpClass(cls):
        super(Rviz, cls).setUpClass()
        home = os.environ.get('ROS_HOME', os.path.expanduser('~/.ros'))
        cls.out = os.path.join(home, 'test_artefacts', 'rviz')
        os.makedirs(cls.out, exist_ok=True)
        for f in glob.glob(os.path.join(cls.out, '*.png')):
            os.remove(f)
        d = free_display()
        cls.display = ':%d' % d
        cls.xvfb = subprocess.Popen(['Xvfb', cls.display, '-screen', '0', '1280x1024x24', '-nolisten', 'tcp'],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 20
        while not os.path.exists('/tmp/.X11-unix/X%d' % d):
            if time.time() > deadline or cls.xvfb.poll() is not None:
                raise RuntimeError('Xvfb did not start on %s' % cls.display)
            time.sleep(0.1)
        config = os.path.join(rospkg.RosPack().get_path('lava_forecast'), 'config', 'rviz', 'forecast.rviz')
        cls.rviz_log = open(os.path.join(cls.out, 'rviz.log'), 'w')
        cls.rviz = subprocess.Popen(['rosrun', 'rviz', 'rviz', '-d', config],
                                    env=dict(os.environ, DISPLAY=cls.display),
                                    stdout=cls.rviz_log, stderr=subprocess.STDOUT)

    @classmethod
    def tearDownClass(cls):
        for p in (cls.rviz, cls.xvfb):
            p.terminate()
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        cls.rviz_log.close()

    def shot(self, name):
        path = os.path.join(self.out, name)
        subprocess.check_call(['import', '-display', self.display, '-window', 'root', path])
        return Image.open(path).convert('RGB')

    def wait_lava(self, name, at_least, timeout=90):
        """Screenshots until at least `at_least` lava pixels show (llvmpipe draws about 9 frames per second, and
        the markers arrive after the forecast); returns the last image and its lava pixels."""
        deadline = time.time() + timeout
        while True:
            self.assertIsNone(self.rviz.poll(), 'rviz exited; see %s/rviz.log' % self.out)
            img = self.shot(name)
            lava = lava_pixels(img)
            if len(lava) >= at_least or time.time() > deadline:
                return img, lava
            time.sleep(2)

    def test_lava_shows_where_the_flow_is_and_follows_it(self):
        h = self.h
        n = h.count()
        h.vent('crater_floor', CRATER, 50.0)
        h.forecast_after(n, lambda f: f.erupted_volume > 0, what='a first forecast with lava')
        img1, lava1 = self.wait_lava('forecast_1.png', 100)
        self.assertGreaterEqual(len(lava1), 100, 'no lava-coloured pixels after the first forecast (%s)' % self.out)
        near = [p for p in lava1 if (p[0] - VENT_PX[0]) ** 2 + (p[1] - VENT_PX[1]) ** 2 <= NEAR_PX ** 2]
        self.assertGreater(len(near), 0.9 * len(lava1),
                           '%d of %d lava pixels are far from the vent' % (len(lava1) - len(near), len(lava1)))

        # 20 min later the nowcast holds 20 min more lava: the crater pond deepens and spreads, so the next
        # forecast's picture must differ around the vent (its pixel count need not grow: the pond's surface rises).
        n = h.count()
        h.set_clock(SIM_T + 1200.0)
        res, _ = h.service('run_forecast')
        self.assertTrue(res.success, res.message)
        h.forecast_after(n, what='a forecast 20 min later')
        time.sleep(5)  # the markers follow the forecast message
        img2, lava2 = self.wait_lava('forecast_2.png', 100)
        self.assertGreaterEqual(len(lava2), 100)
        box = (VENT_PX[0] - NEAR_PX, VENT_PX[1] - NEAR_PX, VENT_PX[0] + NEAR_PX, VENT_PX[1] + NEAR_PX)
        diff = ImageChops.difference(img1.crop(box), img2.crop(box)).convert('L').point(lambda v: 255 if v > 30 else 0)
        changed = sum(1 for v in diff.getdata() if v)
        self.assertGreater(changed, 100, 'the picture around the vent did not change as the flow advanced '
                           '(%d pixels; %d then %d lava pixels)' % (changed, len(lava1), len(lava2)))

if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'rviz', Rviz)
