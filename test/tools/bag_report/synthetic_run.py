# Copyright 2026 ros_sphere_robot maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
A synthetic run written into a bag, whose answers are known in closed form (not a test module).

The shell rolls along +x at v = 0.4 m/s on a plane (radius 0.2 m), the reference leads it by
exactly 0.01 m in y, the pendulum swings q1 = 0.3 sin(2 t) with torque tau1 = 0.5 cos(2 t),
tau2 = 0.2, at 200 Hz for 5 s, and three odom samples are missing.
"""

import math

from geometry_msgs.msg import PoseStamped, Transform, Twist
from nav_msgs.msg import Odometry, Path as PathMsg
import numpy as np
from rclpy.serialization import serialize_message

from ros_sphere_robot import bag as rec

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import (JointTrajectory, JointTrajectoryPoint,
                                 MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint)

V, R, RATE, T_END = 0.4, 0.2, 200.0, 5.0
T0 = 1_000_000_000_000
DROPPED = {400, 401, 700}


def _stamp(msg, t_ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(t_ns), 10**9)
    msg.header.frame_id = 'odom'
    return msg


def write_run(bag_dir, ns='/robot7'):
    """Write the synthetic run into the new bag directory ``bag_dir``; return ``bag_dir``."""
    n = int(T_END * RATE) + 1
    ts = np.arange(n) / RATE
    with rec.BagWriter(bag_dir) as w:
        ch = {name: w.add_topic(f'{ns}/{name}', typ) for name, typ in [
            ('contact_path', 'nav_msgs/msg/Path'), ('goal_path', 'nav_msgs/msg/Path'),
            ('planned_trajectory', 'trajectory_msgs/msg/JointTrajectory'),
            ('planned_shell_trajectory', 'trajectory_msgs/msg/MultiDOFJointTrajectory'),
            ('odom', 'nav_msgs/msg/Odometry'), ('joint_states', 'sensor_msgs/msg/JointState'),
            ('effort_cmd', 'std_msgs/msg/Float64MultiArray')]}
        path = _stamp(PathMsg(), T0)
        for x in (0.0, 1.0, 2.0):
            ps = PoseStamped()
            ps.pose.position.x = x
            path.poses.append(ps)
        w.write(ch['contact_path'], serialize_message(path), T0)
        w.write(ch['goal_path'], serialize_message(path), T0)
        traj = _stamp(JointTrajectory(joint_names=['pendulum_q1', 'pendulum_q2']), T0)
        shell = _stamp(MultiDOFJointTrajectory(joint_names=['shell']), T0)
        for t in ts[::10]:
            p = JointTrajectoryPoint(positions=[0.3 * math.sin(2 * t), 0.0],
                                     velocities=[0.6 * math.cos(2 * t), 0.0],
                                     accelerations=[-1.2 * math.sin(2 * t), 0.0],
                                     effort=[0.5 * math.cos(2 * t), 0.2])
            p.time_from_start.sec, p.time_from_start.nanosec = divmod(round(t * 1e9), 10**9)
            traj.points.append(p)
            tf = Transform()
            tf.translation.x, tf.translation.y, tf.translation.z = V * t, 0.01, R
            tf.rotation.w = 1.0
            tw = Twist()
            tw.linear.x = V
            sp = MultiDOFJointTrajectoryPoint(transforms=[tf], velocities=[tw],
                                              accelerations=[Twist()])
            sp.time_from_start = p.time_from_start
            shell.points.append(sp)
        w.write(ch['planned_trajectory'], serialize_message(traj), T0 + 1)
        w.write(ch['planned_shell_trajectory'], serialize_message(shell), T0 + 2)
        for k, t in enumerate(ts):
            t_ns = T0 + round(t * 1e9)
            if k not in DROPPED:
                # Rolling along +x: rotation about y by theta = x / R; twist in the child frame.
                odom = _stamp(Odometry(), t_ns)
                odom.child_frame_id = 'base_link'
                theta = V * t / R
                odom.pose.pose.position.x, odom.pose.pose.position.z = V * t, R
                odom.pose.pose.orientation.y = math.sin(theta / 2)
                odom.pose.pose.orientation.w = math.cos(theta / 2)
                # floor-frame v = (V, 0, 0), omega = (0, V / R, 0), rotated into the shell frame
                c, s = math.cos(theta), math.sin(theta)
                odom.twist.twist.linear.x, odom.twist.twist.linear.z = c * V, s * V
                odom.twist.twist.angular.y = V / R
                w.write(ch['odom'], serialize_message(odom), t_ns + 100_000)
            js = _stamp(JointState(name=['pendulum_q1', 'pendulum_q2'],
                                   position=[0.3 * math.sin(2 * t), 0.0],
                                   velocity=[0.6 * math.cos(2 * t), 0.0],
                                   effort=[0.5 * math.cos(2 * t), 0.2]), t_ns)
            w.write(ch['joint_states'], serialize_message(js), t_ns + 150_000)
            cmd = Float64MultiArray(data=[0.5 * math.cos(2 * t), 0.2])
            w.write(ch['effort_cmd'], serialize_message(cmd), t_ns + 200_000)
    return bag_dir
