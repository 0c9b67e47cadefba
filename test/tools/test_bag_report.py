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
bag_report: figures and metrics from a bag of a run whose answers are known in closed form.

The synthetic run: the shell rolls along +x at v = 0.4 m/s on a plane (radius 0.2 m), the
reference leads it by exactly 0.01 m in y, the pendulum swings q1 = 0.3 sin(2 t) with torque
tau1 = 0.5 cos(2 t), tau2 = 0.2, at 200 Hz for 5 s, and three odom samples are missing.
"""

import json
import math
from pathlib import Path
import subprocess

from ament_index_python.packages import get_package_prefix
from geometry_msgs.msg import PoseStamped, Transform, Twist
from nav_msgs.msg import Odometry, Path as PathMsg
import numpy as np
import pytest
from rclpy.serialization import serialize_message

from ros_sphere_robot.core import recording as rec
from ros_sphere_robot.tools import bag_report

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


def _write_run(bag_dir, ns='/robot7'):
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


def test_metrics_match_the_closed_form_run(tmp_path):
    bag = _write_run(tmp_path / 'run')
    seen = []
    series = bag_report.load_series(bag, progress=lambda done, total: seen.append((done, total)))
    assert series.namespace == '/robot7'
    assert seen and seen[-1][0] == seen[-1][1], 'progress must reach the total'
    assert np.allclose(series.odom_v[:, 0], V) and np.allclose(series.odom_v[:, 2], 0.0), (
        'child-frame twists rotated back to floor axes give the rolling velocity (V, 0, 0)')
    m = bag_report.compute_metrics(series)
    assert m['rms_error_m'] == pytest.approx(0.01, rel=1e-6), 'the reference leads by 1 cm'
    assert m['max_error_m'] == pytest.approx(0.01, rel=1e-6)
    assert m['final_error_m'] == pytest.approx(0.0, abs=1e-9), 'ends on the goal x = 2 m'
    assert m['final_reference_error_m'] == pytest.approx(0.01, rel=1e-6)
    assert m['peak_torque_nm'] == pytest.approx([0.5, 0.2])
    # integral of 0.25 cos^2(2t) + 0.04 over [0, 5]
    effort = 0.25 * (T_END / 2 + math.sin(4 * T_END) / 8) + 0.04 * T_END
    assert m['effort_n2m2s'] == pytest.approx(effort, rel=1e-4)
    assert m['rates_hz']['joint_states'] == pytest.approx(RATE, rel=1e-9)
    assert m['dropped'] == {'odom': 3, 'joint_states': 0, 'effort_cmd': 0}, (
        'three missing odom samples show as three stamp gaps of one period')
    assert m['complete'] is True


def test_command_drops_are_net_of_receipt_jitter():
    """effort_cmd (no header): a receipt a step late next to one a step early is no loss."""
    n = 400
    stamps = 1_000_000_000 + np.arange(n, dtype=np.int64) * 5_000_000
    rng = np.random.default_rng(1)
    # the recorder's simulated clock moves in whole 5 ms steps: receipts land a step off
    cmd = stamps + rng.choice([-1, 0, 0, 1], n) * 5_000_000
    cmd[0], cmd[-1] = stamps[0], stamps[-1]
    series = bag_report.RunSeries(odom_t=stamps, odom_p=np.zeros((n, 3)),
                                  odom_q=np.tile([0, 0, 0, 1.0], (n, 1)),
                                  odom_v=np.zeros((n, 3)), odom_w=np.zeros((n, 3)),
                                  log_times={'odom': stamps, 'effort_cmd': cmd},
                                  stamps={'odom': stamps})
    assert bag_report.compute_metrics(series)['dropped'] == {'odom': 0, 'effort_cmd': 0}
    series.log_times['effort_cmd'] = np.delete(cmd, [100, 250, 251])
    assert bag_report.compute_metrics(series)['dropped']['effort_cmd'] == 3, 'three lost'


def test_report_writes_its_figures_and_metrics(tmp_path):
    bag = _write_run(tmp_path / 'run')
    out = tmp_path / 'report'
    assert bag_report.main(['bag_report', str(bag), '-o', str(out), '--quiet']) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {'shell_motion.png', 'pendulum.png', 'accel_torque.png',
                     'contact_plane.png', 'contact_sphere.png', 'tracking_error.png',
                     'metrics.json'}
    for name in names - {'metrics.json'}:
        data = (out / name).read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10_000, f'{name} is a PNG plot'
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['rms_error_m'] == pytest.approx(0.01, rel=1e-6)


def test_contact_point_on_the_sphere_follows_the_rolling():
    # Rolling along +x by a quarter turn (about +y) brings the shell's +x point, which was
    # at the front on the equator, down to the floor: the contact point moves from the south
    # pole of the shell frame to its +x axis.
    theta = math.pi / 2
    q = np.array([[0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2)]])
    c = bag_report._rotate(q * np.array([-1, -1, -1, 1.0]), np.array([[0.0, 0.0, -1.0]]))
    assert np.allclose(c, [[1.0, 0.0, 0.0]]), c


def test_help_exits_zero_and_a_missing_bag_fails_cleanly(tmp_path):
    exe = Path(get_package_prefix('ros_sphere_robot')) / 'lib' / 'ros_sphere_robot' / 'bag_report'
    out = subprocess.run([str(exe), '--help'], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.startswith('usage:')
    assert bag_report.main(['bag_report', str(tmp_path / 'nothing'), '--quiet']) == 1


def test_report_of_a_killed_recording_with_recover(tmp_path):
    bag = _write_run(tmp_path / 'run')
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (bag / 'run_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) * 2 // 3])  # what a SIGKILL leaves
    series = bag_report.load_series(cut)
    assert not series.complete and 0 < series.odom_t.size < 998, 'read up to the cut'
    assert bag_report.main(['bag_report', str(cut), '--recover', '--no-plots', '--quiet']) == 0
    metrics = json.loads((cut / 'report' / 'metrics.json').read_text())
    assert metrics['complete'] is True, 'recovered into a finished bag'
    assert metrics['message_counts']['/robot7/odom'] == series.odom_t.size


def test_a_killed_recording_is_recovered_on_open_with_one_message(tmp_path, capsys):
    from rosbags.rosbag2 import Reader
    bag = _write_run(tmp_path / 'run')
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (bag / 'run_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) // 2])  # what a SIGKILL leaves
    kept = rec.read_bag_info(cut).message_count
    assert 0 < kept < rec.read_bag_info(bag).message_count
    assert bag_report.main(['bag_report', str(cut), '--no-plots', '--quiet']) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith('bag_report')]
    assert len(lines) == 1 and 'recovered' in lines[0] and f'{kept} messages kept' in lines[0], (
        f'one line says the bag was recovered and how many messages were kept: {lines}')
    metrics = json.loads((cut / 'report' / 'metrics.json').read_text())
    assert metrics['complete'] is True and metrics['recovered'] is True
    with Reader(cut) as reader:
        assert reader.message_count == kept, 'rosbags opens the recovered bag, same count'
        assert {c.topic: c.msgcount for c in reader.connections} == metrics['message_counts']


def test_no_recover_reports_a_killed_recording_as_it_is(tmp_path, capsys):
    bag = _write_run(tmp_path / 'run')
    cut = tmp_path / 'cut'
    cut.mkdir()
    data = (bag / 'run_0.mcap').read_bytes()
    (cut / 'cut_0.mcap').write_bytes(data[:len(data) // 2])
    assert bag_report.main(['bag_report', str(cut), '--no-recover', '--no-plots',
                            '--quiet']) == 0
    assert 'not rewriting it' in capsys.readouterr().out
    assert (cut / 'cut_0.mcap').read_bytes() == data[:len(data) // 2], 'the file is untouched'
    metrics = json.loads((cut / 'report' / 'metrics.json').read_text())
    assert metrics['complete'] is False and metrics['recovered'] is False
