#!/usr/bin/python3
"""The README's rviz picture (docs/images/rviz_forecast.png): the demo scenario in rviz on Xvfb, photographed.

usage: scripts/rviz_screenshot.py [OUT.png] [--at SCENARIO_S] [--horizon S] [--spacing M] [--start ISO_UTC]
(scripts/rviz-screenshot builds, sources devel/setup.bash and runs this; the node's and rviz's output go to
$ROS_HOME/rviz_screenshot.log)

It runs the node as launch/forecast.launch does (CPU, 30 m particles, as demo.launch) on sim time, with its own
master on a free port, and plays config/scenarios/st_helens.yaml at its own pace instead of the demo's x120: it
moves /clock to each observation's time and sends it (as scripts/vent_observer.py builds them), up to scenario
time --at (default 7800 s: both vents erupting, before the crater survey), asks for one forecast of --horizon
(default 1800 s, the demo's), and screenshots rviz (config/rviz/forecast.rviz, as test/ros/test_rviz.py runs it)
once the markers have come and settled. The clock is set so that the forecast starts at --start (default
2026-12-17T14:05:00Z). The picture is the 1280 x 720 rviz window at the screen's top-left corner.
"""
import argparse
import calendar
import os
import socket
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
WINDOW = (0, 0, 1280, 720)  # the rviz window of config/rviz/forecast.rviz [px]: left, top, right, bottom


def free_port():
    with socket.socket() as s:
        s.bind(('localhost', 0))
        return s.getsockname()[1]


def free_display():
    for d in range(91, 140):
        if not os.path.exists('/tmp/.X%d-lock' % d) and not os.path.exists('/tmp/.X11-unix/X%d' % d):
            return d
    raise RuntimeError('no free X display number in :91..:139')


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('out', nargs='?', default=os.path.join(ROOT, 'docs', 'images', 'rviz_forecast.png'))
    ap.add_argument('--at', type=float, default=7800.0, help='scenario time of the forecast [s]')
    ap.add_argument('--horizon', type=float, default=1800.0, help='forecast horizon [s]')
    ap.add_argument('--spacing', type=float, default=30.0, help='particle spacing [m] (the demo: 30)')
    ap.add_argument('--start', default='2026-12-17T14:05:00Z', help="the forecast's UTC start")
    args = ap.parse_args()
    start = calendar.timegm(time.strptime(args.start, '%Y-%m-%dT%H:%M:%SZ'))
    t0 = start - args.at  # sim time of scenario time 0 [s]

    os.environ['ROS_MASTER_URI'] = 'http://localhost:%d' % free_port()
    procs = []
    log = open(os.path.join(os.environ.get('ROS_HOME', '/tmp'), 'rviz_screenshot.log'), 'w')
    try:
        d = free_display()
        display = ':%d' % d
        procs.append(subprocess.Popen(['Xvfb', display, '-screen', '0', '1280x1024x24', '-nolisten', 'tcp'],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        procs.append(subprocess.Popen(
            ['roslaunch', 'lava_forecast', 'forecast.launch', 'use_sim_time:=true', 'backend:=cpu',
             'particle_spacing:=%g' % args.spacing, 'forecast_period:=0', 'horizon:=%g' % args.horizon],
            stdout=log, stderr=subprocess.STDOUT))
        while not os.path.exists('/tmp/.X11-unix/X%d' % d):
            time.sleep(0.1)
        run(args, t0, start, display, procs, log)
    finally:
        for p in reversed(procs):
            p.terminate()
            try:
                p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()
        log.close()


def run(args, t0, start, display, procs, log):
    import rospy
    from diagnostic_msgs.msg import DiagnosticArray
    from lava_forecast.msg import FlowForecast, TerrainMap, VentObservation
    from PIL import Image
    from rosgraph_msgs.msg import Clock
    from std_srvs.srv import Trigger
    sys.path.insert(0, HERE)
    import vent_observer

    deadline = time.time() + 60
    while True:  # roslaunch brings the master up
        try:
            rospy.init_node('rviz_screenshot', anonymous=True)
            break
        except Exception:
            if time.time() > deadline:
                raise
            time.sleep(0.5)
    state = {'clock': t0, 'node_clock': -1.0, 'forecast': None}
    clock_pub = rospy.Publisher('/clock', Clock, queue_size=1)

    def tick():
        m = Clock()
        while not rospy.is_shutdown():
            m.clock = rospy.Time.from_sec(state['clock'])
            clock_pub.publish(m)
            time.sleep(0.05)
    threading.Thread(target=tick, daemon=True).start()
    rospy.Subscriber('/diagnostics', DiagnosticArray,
                     lambda a: state.__setitem__('node_clock', a.header.stamp.to_sec()))
    rospy.Subscriber('forecast', FlowForecast, lambda f: state.__setitem__('forecast', f))
    vent_pub = rospy.Publisher('vents', VentObservation, queue_size=10, latch=True)
    terrain_pub = rospy.Publisher('terrain', TerrainMap, queue_size=2, latch=True)

    def wait(pred, what, timeout=300):
        end = time.time() + timeout
        while not pred():
            if time.time() > end:
                raise RuntimeError('timed out waiting for ' + what)
            time.sleep(0.1)

    def set_clock(t):
        state['clock'] = t
        wait(lambda: abs(state['node_clock'] - t) < 1e-3, "the node's clock at %.0f" % t)

    wait(lambda: vent_pub.get_num_connections() > 0 and terrain_pub.get_num_connections() > 0, 'the node')
    config = os.path.join(ROOT, 'config', 'rviz', 'forecast.rviz')
    procs.append(subprocess.Popen(['rviz', '-d', config], env=dict(os.environ, DISPLAY=display),
                                  stdout=log, stderr=subprocess.STDOUT))
    _, obs = vent_observer.load(vent_observer.default_scenario())
    for o in obs:
        if float(o['t']) > args.at:
            break
        set_clock(t0 + float(o['t']))
        m = vent_observer.terrain_msg(o['terrain_patch'], 'map') if 'terrain_patch' in o else vent_observer.vent_msg(o, 'map')
        m.header.stamp = rospy.Time.from_sec(state['clock'])  # this process may have started before /use_sim_time
        (terrain_pub if 'terrain_patch' in o else vent_pub).publish(m)
        print('[screenshot] t = %g s: %s' % (float(o['t']), o.get('vent_id', 'terrain survey')), flush=True)
    set_clock(start)
    rospy.wait_for_service('/forecast_node/run_forecast', 60)
    rospy.ServiceProxy('/forecast_node/run_forecast', Trigger)()
    wait(lambda: state['forecast'] is not None and abs(state['forecast'].header.stamp.to_sec() - start) < 1e-3,
         'the forecast from %s' % args.start, timeout=600)
    f = state['forecast']
    print('[screenshot] forecast: %d particles, erupted %.4g m3, %.1f s wall' %
          (f.particles, f.erupted_volume, f.wall_time), flush=True)
    # llvmpipe draws a few frames a second and the markers follow the forecast: shoot until two shots agree.
    shot = os.path.join(os.environ.get('ROS_HOME', '/tmp'), 'rviz_screenshot_screen.png')
    prev = None
    for _ in range(30):
        time.sleep(4)
        subprocess.check_call(['import', '-display', display, '-window', 'root', shot])
        img = Image.open(shot).convert('RGB').crop(WINDOW)
        if prev is not None and img.tobytes() == prev.tobytes():
            break
        prev = img
    os.remove(shot)
    img.save(args.out, optimize=True)
    print('[screenshot] %s (%d x %d)' % (args.out, img.size[0], img.size[1]), flush=True)


if __name__ == '__main__':
    main()
