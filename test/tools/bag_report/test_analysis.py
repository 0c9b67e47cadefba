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
bag_report.analysis: series and metrics of a bag whose answers are known in closed form.

The synthetic run of :mod:`.synthetic_run`; the command-drop count on synthetic receive times;
the rotations against the quaternion formula the module had before it used the kinematics
helpers; and no matplotlib or rclpy with the module.
"""

import math
import subprocess
import sys

import numpy as np
import pytest

from ros_sphere_robot.tools.bag_report import analysis

from .synthetic_run import RATE, T_END, V, write_run


def test_metrics_match_the_closed_form_run(tmp_path):
    bag = write_run(tmp_path / 'run')
    seen = []
    series = analysis.load_series(bag, progress=lambda done, total: seen.append((done, total)))
    assert series.namespace == '/robot7'
    assert seen and seen[-1][0] == seen[-1][1], 'progress must reach the total'
    assert np.allclose(series.odom_v[:, 0], V) and np.allclose(series.odom_v[:, 2], 0.0), (
        'child-frame twists rotated back to floor axes give the rolling velocity (V, 0, 0)')
    m = analysis.compute_metrics(series)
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
    series = analysis.RunSeries(odom_t=stamps, odom_p=np.zeros((n, 3)),
                                odom_q=np.tile([0, 0, 0, 1.0], (n, 1)),
                                odom_v=np.zeros((n, 3)), odom_w=np.zeros((n, 3)),
                                log_times={'odom': stamps, 'effort_cmd': cmd},
                                stamps={'odom': stamps})
    assert analysis.compute_metrics(series)['dropped'] == {'odom': 0, 'effort_cmd': 0}
    series.log_times['effort_cmd'] = np.delete(cmd, [100, 250, 251])
    assert analysis.compute_metrics(series)['dropped']['effort_cmd'] == 3, 'three lost'


def test_contact_point_on_the_sphere_follows_the_rolling():
    # Rolling along +x by a quarter turn (about +y) brings the shell's +x point, which was
    # at the front on the equator, down to the floor: the contact point moves from the south
    # pole of the shell frame to its +x axis.
    theta = math.pi / 2
    q = np.array([[0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2)]])
    c = analysis.contact_on_shell(q)
    assert np.allclose(c, [[1.0, 0.0, 0.0]]), c


def _rotate_by_formula(quat, v):
    """Rotate v (N, 3) by quaternions (N, 4) as bag_report did: v + w t + u x t, t = 2 u x v."""
    u, w = quat[:, :3], quat[:, 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def test_rotations_match_the_quaternion_formula_and_bad_rows_give_nan():
    rng = np.random.default_rng(15)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    v = rng.normal(size=(500, 3))
    assert np.allclose(analysis._rotate(q, v), _rotate_by_formula(q, v), rtol=0, atol=1e-12)
    conj = q * np.array([-1.0, -1.0, -1.0, 1.0])
    assert np.allclose(analysis.contact_on_shell(q),
                       _rotate_by_formula(conj, np.tile([0.0, 0.0, -1.0], (500, 1))),
                       rtol=0, atol=1e-12)
    q[3] = np.nan
    q[7] = 0.0
    r = analysis._rotate(q, v)
    assert np.isnan(r[[3, 7]]).all() and np.isfinite(np.delete(r, [3, 7], axis=0)).all(), (
        'a row without an orientation gives NaN, the others are rotated')
    assert analysis._rotate(np.zeros((0, 4)), np.zeros((0, 3))).shape == (0, 3)


def test_the_analysis_imports_neither_matplotlib_nor_rclpy():
    code = ('import sys\n'
            'import ros_sphere_robot.tools.bag_report.analysis\n'
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'matplotlib', 'rclpy'}))\n"
            'import ros_sphere_robot.tools.bag_report\n'
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'matplotlib', 'rclpy'}))\n")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split('\n')[:2] == ['[]', '[]'], (
        f'matplotlib is imported by plot_report only, rclpy never: {out.stdout}')
