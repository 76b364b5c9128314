#!/usr/bin/python3
"""rviz on Xvfb with config/rviz/forecast.rviz, judged from its pixels.

The shipped view is an Orbit camera 2 km from the tf frame `flow`, which forecast_node keeps at the centroid of
the inundated cells, looking south from 31 degrees above the horizon (45 degree field of view). rviz 1.14 /
Qt 5.15 on Debian 12 lays out its 1280 x 720 window at the screen's top-left corner with the 3-D panel at
x 364-1262, y 60-690 px; the panel's centre, (813, 375) px, is where the flow's centroid appears. The markers
put the title (UTC start + horizon, inundated area; white text) at the top of that panel, about x 600-1000,
y 95-150 px, and the legend's swatches (lava palette) at its right, about x 1114-1142, y 290-468 px. So:
  * the lava-coloured pixels outside the legend cluster around the panel's centre (90% within 160 px; the flow
    of the test is a crater pond 200 m across, about 100 px): the camera is on the flow;
  * the legend box shows at least four of its five palette colours, and the title box white text;
  * a forecast 20 min later looks different around the centre, and its lava is still centred: the view
    follows the flow.
The tolerances allow a few tens of pixels of layout difference between Qt themes and fonts.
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

PANEL = (364, 60, 1262, 690)      # the 3-D panel [px]: left, top, right, bottom
CENTRE = (813, 375)               # its centre, where the flow frame is drawn [px]
NEAR_PX = 160                     # lava within this of the centre counts as "where the flow is" [px]
LEGEND = (1090, 270, 1170, 490)   # the legend's swatches, with a margin [px]
TITLE = (560, 85, 1070, 160)      # the title's two lines [px]


def inside(p, box):
    return box[0] <= p[0] < box[2] and box[1] <= p[1] < box[3]


def lava_pixels(img, box=PANEL):
    """Pixels of the lava palette (red-dominant; the terrain mesh is grey, the background dark grey)."""
    px = img.load()
    out = []
    x0, y0, x1, y1 = box
    for y in range(y0, y1, 2):
        for x in range(x0, x1, 2):
            r, g, b = px[x, y]
            if r >= 120 and r > g + 40 and b < 130:
                out.append((x, y))
    return out


def flow_pixels(img):
    return [p for p in lava_pixels(img) if not inside(p, LEGEND)]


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
        """Screenshots until at least `at_least` lava pixels of the flow show (llvmpipe draws about 9 frames per
        second, and the markers arrive after the forecast); returns the last image and those pixels."""
        deadline = time.time() + timeout
        while True:
            self.assertIsNone(self.rviz.poll(), 'rviz exited; see %s/rviz.log' % self.out)
            img = self.shot(name)
            lava = flow_pixels(img)
            if len(lava) >= at_least or time.time() > deadline:
                return img, lava
            time.sleep(2)

    def assert_centred(self, lava, what):
        near = [p for p in lava if (p[0] - CENTRE[0]) ** 2 + (p[1] - CENTRE[1]) ** 2 <= NEAR_PX ** 2]
        self.assertGreater(len(near), 0.9 * len(lava), '%s: %d of %d lava pixels are far from the centre (%s)' %
                           (what, len(lava) - len(near), len(lava), self.out))

    def test_lava_shows_where_the_flow_is_and_follows_it(self):
        h = self.h
        n = h.count()
        h.vent('crater_floor', CRATER, 50.0)
        h.forecast_after(n, lambda f: f.erupted_volume > 0, what='a first forecast with lava')
        img1, lava1 = self.wait_lava('forecast_1.png', 100)
        self.assertGreaterEqual(len(lava1), 100, 'no lava-coloured pixels after the first forecast (%s)' % self.out)
        self.assert_centred(lava1, 'the first forecast')

        # The legend: its swatches, told apart by their green (the palette runs from (150, 10, 0) to (255, 235,
        # 120)), four of five at least, whatever the lava's own colours.
        px = img1.load()
        greens = {px[x, y][1] // 40 for x, y in lava_pixels(img1, LEGEND)}
        self.assertGreaterEqual(len(greens), 4, 'the legend shows %d palette colours (%s)' % (len(greens), self.out))
        white = sum(1 for y in range(TITLE[1], TITLE[3]) for x in range(TITLE[0], TITLE[2]) if min(px[x, y]) >= 250)
        self.assertGreater(white, 300, 'no title text at the top of the view (%d white pixels; %s)' % (white, self.out))

        # 20 min later the nowcast holds 20 min more lava: the crater pond deepens and spreads, so the next
        # forecast's picture must differ around the centre (its pixel count need not grow: the pond's surface
        # rises), and the view, following the flow, keeps it centred.
        n = h.count()
        h.set_clock(SIM_T + 1200.0)
        res, _ = h.service('run_forecast')
        self.assertTrue(res.success, res.message)
        h.forecast_after(n, what='a forecast 20 min later')
        time.sleep(5)  # the markers follow the forecast message
        img2, lava2 = self.wait_lava('forecast_2.png', 100)
        self.assertGreaterEqual(len(lava2), 100)
        self.assert_centred(lava2, 'the forecast 20 min later')
        box = (CENTRE[0] - NEAR_PX, CENTRE[1] - NEAR_PX, CENTRE[0] + NEAR_PX, CENTRE[1] + NEAR_PX)
        diff = ImageChops.difference(img1.crop(box), img2.crop(box)).convert('L').point(lambda v: 255 if v > 30 else 0)
        changed = sum(1 for v in diff.getdata() if v)
        self.assertGreater(changed, 100, 'the picture around the centre did not change as the flow advanced '
                           '(%d pixels; %d then %d lava pixels)' % (changed, len(lava1), len(lava2)))

if __name__ == '__main__':
    rostest.rosrun('lava_forecast', 'rviz', Rviz)
