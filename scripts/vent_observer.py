#!/usr/bin/python3
"""Scripted observer: replays a scenario file (config/scenarios/*.yaml) as drone observations: vent
observations (lava_forecast/VentObservation on `vents`) and terrain surveys (lava_forecast/TerrainMap on
`terrain`, read from an ESRI ASCII grid; a survey of part of the map is a patch).

Private parameters:
  ~scenario    scenario file (default: the package's config/scenarios/st_helens.yaml)
  ~time_scale  scenario seconds per second of ROS time (default 60: the St Helens timeline takes 3 minutes)
  ~start_delay ROS seconds to wait, once the forecast node is subscribed, before the first observation (default 1)
  ~loop        start over after the last observation (default false)
  ~report      print one line per forecast received on `forecast` (default false)
  ~exit_when_done  after the last observation, wait for the first forecast stamped at or after it, then exit
               (default false; demo.launch marks the observer required, so roslaunch stops with it)
  ~done_timeout    give up waiting for that forecast after this many wall seconds, exiting 1 (default 600)
Each message is stamped with the ROS time at which it is sent (the node applies the rate from then on).

A vent observation gives its position as `x`, `y` in the scenario's `frame_id` (or its own `frame_id`), or as `lat`,
`lon` (WGS 84 [deg]), sent with the message's `geographic` flag: the node places it in its DEM's CRS.
"""
import math
import os
import sys
import threading
import time

import rospy
import yaml
from lava_forecast.msg import FlowForecast, TerrainMap, VentObservation


def default_scenario():
    try:
        import rospkg
        root = rospkg.RosPack().get_path('lava_forecast')
    except Exception:  # not on ROS_PACKAGE_PATH: next to this script
        root = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
    return os.path.join(root, 'config', 'scenarios', 'st_helens.yaml')


def load(path):
    """(frame_id, observations sorted by t). Relative terrain_patch paths are made relative to the scenario."""
    with open(path) as f:
        doc = yaml.safe_load(f)
    obs = sorted(doc.get('observations', []), key=lambda o: float(o['t']))
    if not obs:
        raise ValueError('%s: no observations' % path)
    for o in obs:
        if 'terrain_patch' not in o:
            geographic = 'lat' in o or 'lon' in o
            need = ('lat', 'lon') if geographic else ('x', 'y')
            missing = [k for k in need if k not in o]
            if missing or (geographic and ('x' in o or 'y' in o)):
                raise ValueError('%s: vent observation at t = %s needs either x and y or lat and lon (got %s)'
                                 % (path, o.get('t'), ', '.join(sorted(k for k in ('x', 'y', 'lat', 'lon') if k in o))
                                    or 'none'))
        if 'terrain_patch' in o and not os.path.isabs(o['terrain_patch']):
            o['terrain_patch'] = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)),
                                                               o['terrain_patch']))
    return doc.get('frame_id', 'map'), obs


def read_ascii_grid(path):
    """An ESRI ASCII grid: (header dict with lower-case keys, rows north to south as lists of floats), with
    NODATA_value cells as NaN; the CRS from the .prj next to it ('' without one)."""
    keys = ('ncols', 'nrows', 'xllcorner', 'yllcorner', 'xllcenter', 'yllcenter', 'cellsize', 'nodata_value')
    hdr, values = {}, []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if not values and parts[0].lower() in keys:
                hdr[parts[0].lower()] = float(parts[1])
            else:
                values.extend(float(v) for v in parts)
    cols, rows = int(hdr['ncols']), int(hdr['nrows'])
    if len(values) != cols * rows:
        raise ValueError('%s: %d values for %d x %d cells' % (path, len(values), cols, rows))
    nodata = hdr.get('nodata_value')
    if nodata is not None:
        values = [math.nan if v == nodata else v for v in values]
    if 'xllcenter' in hdr:  # cell-centre registration: make it the corner
        hdr['xllcorner'] = hdr['xllcenter'] - 0.5 * hdr['cellsize']
        hdr['yllcorner'] = hdr['yllcenter'] - 0.5 * hdr['cellsize']
    prj = os.path.splitext(path)[0] + '.prj'
    crs = open(prj).read().strip() if os.path.exists(prj) else ''
    return hdr, [values[r * cols:(r + 1) * cols] for r in range(rows)], crs


def terrain_msg(path, frame_id):
    hdr, rows, crs = read_ascii_grid(path)
    m = TerrainMap()
    m.header.stamp = rospy.Time.now()
    m.header.frame_id = frame_id
    m.info.map_load_time = m.header.stamp
    m.info.resolution = hdr['cellsize']
    m.info.width, m.info.height = int(hdr['ncols']), int(hdr['nrows'])
    m.info.origin.position.x, m.info.origin.position.y = hdr['xllcorner'], hdr['yllcorner']
    m.info.origin.orientation.w = 1.0
    m.elevation = [v for row in reversed(rows) for v in row]  # ROS order: row 0 = south
    m.crs = crs
    return m


def vent_msg(o, frame_id):
    m = VentObservation()
    m.header.stamp = rospy.Time.now()
    m.header.frame_id = o.get('frame_id', frame_id)
    m.vent_id = str(o['vent_id'])
    if 'lat' in o:  # WGS 84: the node places it in its DEM's CRS, whatever the frame
        m.geographic = True
        m.latitude, m.longitude = float(o['lat']), float(o['lon'])
    else:
        m.position.x = float(o['x'])
        m.position.y = float(o['y'])
        m.position.z = float(o.get('z', 0.0))
    m.effusion_rate = float(o.get('rate', 0.0))
    m.effusion_rate_stddev = float(o.get('stddev', 0.0))
    m.temperature = float(o.get('temperature', 0.0))
    m.active = bool(o.get('active', True))
    return m


class Reporter(object):
    """Prints one line per forecast, with the latency of the observations it is the first to include (ROS time
    from an observation's stamp to the forecast's arrival), and remembers the latest forecast stamp."""

    def __init__(self, report):
        self.report = report
        self.latest = None
        self.count = 0
        self.pending = []  # (stamp, what) of observations no forecast has included yet
        self.lock = threading.Lock()
        rospy.Subscriber('forecast', FlowForecast, self.on_forecast, queue_size=5)

    def sent(self, stamp, what):
        with self.lock:
            self.pending.append((stamp, what))

    def on_forecast(self, f):
        now = rospy.Time.now()
        with self.lock:
            self.count += 1
            self.latest = f.header.stamp
            done = [p for p in self.pending if p[0] <= f.header.stamp]
            self.pending = [p for p in self.pending if p[0] > f.header.stamp]
        if self.report:
            lat = ''.join(', latency of %s %.1f s' % (what, (now - t).to_sec()) for t, what in done)
            print('[demo] forecast %d: start %.1f s, horizon %g s, %d particles, wall %.2f s, speed-up x%.0f, '
                  'erupted %.6g m3 = resident %.6g + outflow %.6g%s' %
                  (self.count, f.header.stamp.to_sec(), f.horizon, f.particles, f.wall_time, f.speedup,
                   f.erupted_volume, f.resident_volume, f.outflow_volume, lat), flush=True)

    def stamped_since(self, t):
        with self.lock:
            return self.latest is not None and self.latest >= t


def main():
    rospy.init_node('vent_observer')
    path = rospy.get_param('~scenario', '') or default_scenario()
    scale = float(rospy.get_param('~time_scale', 60.0))
    delay = float(rospy.get_param('~start_delay', 1.0))
    loop = bool(rospy.get_param('~loop', False))
    exit_when_done = bool(rospy.get_param('~exit_when_done', False))
    done_timeout = float(rospy.get_param('~done_timeout', 600.0))
    if scale <= 0:
        rospy.logfatal('vent_observer: ~time_scale must be positive (got %g)', scale)
        return 2
    frame_id, obs = load(path)
    reporter = Reporter(bool(rospy.get_param('~report', False)))
    vent_pub = rospy.Publisher('vents', VentObservation, queue_size=10, latch=True)
    terrain_pub = rospy.Publisher('terrain', TerrainMap, queue_size=2, latch=True)
    rospy.loginfo('vent_observer: %s: %d observations over %g s of scenario time (x%g)', path, len(obs),
                  float(obs[-1]['t']), scale)
    t_end = time.time() + 60.0
    while vent_pub.get_num_connections() == 0 and time.time() < t_end and not rospy.is_shutdown():
        time.sleep(0.05)
    rospy.sleep(delay)
    last = None
    while not rospy.is_shutdown():
        t0 = rospy.Time.now()
        for o in obs:
            due = t0 + rospy.Duration(float(o['t']) / scale)
            while not rospy.is_shutdown() and rospy.Time.now() < due:
                rospy.sleep(min(0.1, max(0.0, (due - rospy.Time.now()).to_sec())))
            if rospy.is_shutdown():
                return 0
            if 'terrain_patch' in o:
                m = terrain_msg(o['terrain_patch'], o.get('frame_id', frame_id))
                terrain_pub.publish(m)
                rospy.loginfo('vent_observer: t = %g s: terrain survey %s (%d x %d cells of %g m)', float(o['t']),
                              os.path.basename(o['terrain_patch']), m.info.width, m.info.height, m.info.resolution)
            else:
                m = vent_msg(o, frame_id)
                vent_pub.publish(m)
                rospy.loginfo('vent_observer: t = %g s: vent %s %s, %g m3/s', float(o['t']), m.vent_id,
                              'active' if m.active else 'stopped', m.effusion_rate)
            last = m.header.stamp
            reporter.sent(last, 't = %g s' % float(o['t']))
        if not loop:
            break
    if exit_when_done:
        rospy.loginfo('vent_observer: scenario done; waiting for a forecast from %.3f on', last.to_sec())
        t_end = time.time() + done_timeout
        while not reporter.stamped_since(last) and time.time() < t_end and not rospy.is_shutdown():
            time.sleep(0.1)
        if not reporter.stamped_since(last):
            rospy.logerr('vent_observer: no forecast from %.3f on within %g s', last.to_sec(), done_timeout)
            return 1
        rospy.loginfo('vent_observer: the forecast after the last observation is out: done')
        time.sleep(1.0)  # let the node write its outputs (it does so right after publishing)
        return 0
    rospy.spin()  # keep the latched last observations available
    return 0


if __name__ == '__main__':
    try:
        sys.exit(main())
    except rospy.ROSInterruptException:
        pass
