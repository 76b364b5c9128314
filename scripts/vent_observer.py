#!/usr/bin/python3
"""Scripted observer: replays a scenario file (config/scenarios/*.yaml) as lava_forecast/VentObservation messages.

Private parameters:
  ~scenario    scenario file (default: the package's config/scenarios/st_helens.yaml)
  ~time_scale  scenario seconds per second of ROS time (default 60: the St Helens timeline takes 3 minutes)
  ~start_delay ROS seconds to wait before the first observation, so that the forecast node is subscribed (default 2)
  ~loop        start over after the last observation (default false)
Each message is stamped with the ROS time at which it is sent (the node applies the rate from then on).
"""
import os

import rospy
import yaml
from lava_forecast.msg import VentObservation


def default_scenario():
    try:
        import rospkg
        root = rospkg.RosPack().get_path('lava_forecast')
    except Exception:  # not on ROS_PACKAGE_PATH: next to this script
        root = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
    return os.path.join(root, 'config', 'scenarios', 'st_helens.yaml')


def load(path):
    with open(path) as f:
        doc = yaml.safe_load(f)
    obs = sorted(doc.get('observations', []), key=lambda o: float(o['t']))
    if not obs:
        raise ValueError('%s: no observations' % path)
    return doc.get('frame_id', 'map'), obs


def to_msg(o, frame_id):
    m = VentObservation()
    m.header.stamp = rospy.Time.now()
    m.header.frame_id = o.get('frame_id', frame_id)
    m.vent_id = str(o['vent_id'])
    m.position.x = float(o['x'])
    m.position.y = float(o['y'])
    m.position.z = float(o.get('z', 0.0))
    m.effusion_rate = float(o.get('rate', 0.0))
    m.effusion_rate_stddev = float(o.get('stddev', 0.0))
    m.temperature = float(o.get('temperature', 0.0))
    m.active = bool(o.get('active', True))
    return m


def main():
    rospy.init_node('vent_observer')
    path = rospy.get_param('~scenario', '') or default_scenario()
    scale = float(rospy.get_param('~time_scale', 60.0))
    delay = float(rospy.get_param('~start_delay', 2.0))
    loop = bool(rospy.get_param('~loop', False))
    if scale <= 0:
        rospy.logfatal('vent_observer: ~time_scale must be positive (got %g)', scale)
        return 2
    frame_id, obs = load(path)
    pub = rospy.Publisher('vents', VentObservation, queue_size=10, latch=True)
    rospy.loginfo('vent_observer: %s: %d observations over %g s of scenario time (x%g)', path, len(obs),
                  float(obs[-1]['t']), scale)
    rospy.sleep(delay)
    while not rospy.is_shutdown():
        t0 = rospy.Time.now()
        for o in obs:
            due = t0 + rospy.Duration(float(o['t']) / scale)
            while not rospy.is_shutdown() and rospy.Time.now() < due:
                rospy.sleep(min(0.1, max(0.0, (due - rospy.Time.now()).to_sec())))
            if rospy.is_shutdown():
                return 0
            m = to_msg(o, frame_id)
            pub.publish(m)
            rospy.loginfo('vent_observer: t = %g s: vent %s %s, %g m3/s', float(o['t']), m.vent_id,
                          'active' if m.active else 'stopped', m.effusion_rate)
        if not loop:
            break
    rospy.spin()  # keep the latched last observation available
    return 0


if __name__ == '__main__':
    try:
        raise SystemExit(main())
    except rospy.ROSInterruptException:
        pass
