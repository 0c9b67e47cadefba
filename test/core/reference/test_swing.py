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

"""One swing rolled along a straight line (core/reference/swing.py)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from ros_sphere_robot.core import _fat_kernels
from ros_sphere_robot.core.actuator import ActuatorParams
from ros_sphere_robot.core.dynamics import accelerations
from ros_sphere_robot.core.errors import GimbalSingularityError, UnreachableError
from ros_sphere_robot.core.harness import run_closed_loop
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.planner import PlanLimits
from ros_sphere_robot.core.reference import plan_polyline, ReferenceOptions
import yaml

from .common import PARAMS, START


def test_straight_segment_matches_hoop_pendulum(planner):
    """Rolling along the shell's x axis, tau1 is the hoop's motor torque and tau2 = 0."""
    traj = plan_polyline(START, [[0.5, 0.0]], PARAMS, planner=planner)
    ts = np.linspace(0.0, traj.duration, 301)[1:]
    ref = traj.sample_many(ts, 'left')  # at the end: the last value of the swing
    plan = traj._swings[0].plan
    hoop = plan.sample(ts)
    np.testing.assert_allclose(ref.tau_ff[:, 0], hoop.physical_input, atol=1e-12)
    np.testing.assert_allclose(ref.tau_ff[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.q[:, 0], hoop.theta - hoop.phi, atol=1e-12,
                               err_msg='q1 = theta - phi in straight rolling along x')
    np.testing.assert_allclose(ref.position[:, 0], PARAMS.shell_radius * hoop.phi, atol=1e-12)
    assert np.abs(ref.residual).max() < 1e-12


def test_residual_of_shell_equations_vanishes_on_straight_segments(polyline_traj):
    ref = polyline_traj.sample_rate(200.0)
    scale = np.abs(ref.tau_ff).max()
    assert np.abs(ref.residual).max() < 1e-12 * max(scale, 1.0), \
        'straight rolling with the pendulum in the plane of travel is exactly feasible'
    assert np.abs(ref.tau_ff[:, 1]).max() > 1e-3, 'oblique segments need the second motor'


def test_reference_is_consistent_with_the_full_model(polyline_traj):
    """Derivatives are those of the positions, and the model's forward dynamics agree."""
    traj = polyline_traj
    h = 1e-6
    R = PARAMS.shell_radius
    for t in np.linspace(0.01, traj.duration - 0.01, 23):
        a, b, c = (traj.sample(t - h), traj.sample(t), traj.sample(t + h))
        np.testing.assert_allclose((c.q - a.q) / (2 * h), b.q_dot, atol=1e-5)
        np.testing.assert_allclose((c.q_dot - a.q_dot) / (2 * h), b.q_ddot, atol=1e-3)
        np.testing.assert_allclose((c.omega - a.omega) / (2 * h), b.omega_dot, atol=1e-4)
        v = R * np.array([b.omega[1], -b.omega[0]])
        np.testing.assert_allclose((c.position - a.position) / (2 * h), v, atol=1e-7,
                                   err_msg='rolling without slipping')
        # quaternion rate = 0.5 (omega, 0) * quat (omega in floor axes)
        w = np.append(b.omega, 0.0)
        x, y, z, s = b.quaternion
        q_mat = np.array([[s, z, -y, x], [-z, s, x, y], [y, -x, s, z], [-x, -y, -z, s]])
        np.testing.assert_allclose((c.quaternion - a.quaternion) / (2 * h), 0.5 * q_mat @ w,
                                   atol=1e-6)
        acc = accelerations(PARAMS, b.state_array(), b.tau_ff)
        np.testing.assert_allclose(acc, np.concatenate([b.omega_dot, b.q_ddot]), atol=1e-9,
                                   err_msg='tau_ff must produce the planned accelerations')


def test_the_swing_check_raises_the_gimbal_singularity_error(planner):
    """Without tacking, the check's own error reaches the caller, as an UnreachableError."""
    with pytest.raises(GimbalSingularityError, match='segment 0 .* min_gimbal_cos') as info:
        plan_polyline(START, [[0.0, 0.5]], PARAMS, options=ReferenceOptions(auto_tack=False),
                      planner=planner)
    assert isinstance(info.value, UnreachableError)


def _pendulum_rate(x):
    e_dot = _fat_kernels._pendulum_kinematics(x[2:6].copy(), x[6:9].copy(), x[9:11].copy(),
                                              x[11:13].copy())[2]
    return float(np.linalg.norm(e_dot))


def test_a_swing_needing_gimbal_rates_beyond_the_motors_is_tacked_not_rolled():
    """
    Near the singularity the gimbal rate grows as 1 / |cos q2|: a plan must not need more.

    From this attitude the straight 0.5 m (the stack's gentle swing limits) stays outside
    min_gimbal_cos (|cos q2| >= 0.101) but needs 31-33 rad/s of gimbal rate, more than the
    motors' governor (ActuatorParams.rate_limit 30 rad/s). Rolled anyway, with the motors in
    the loop, the pendulum whips past the supervisor's 12 rad/s and the robot leaves the
    path by centimetres; with the stack's rate check (config/trajectory_generator.yaml,
    24 rad/s) the segment is refused and, with auto_tack, rolled as a zigzag that the same
    loop tracks to a fraction of a mm.
    """
    config = yaml.safe_load((Path(__file__).resolve().parents[3] / 'config'
                             / 'trajectory_generator.yaml').read_text())
    checked = ReferenceOptions(**config['/**/trajectory_generator']['ros__parameters']
                               ['reference'])
    limits = PlanLimits(max_swing_rad=0.2, max_swing_rate_rad_s=2.0, max_duration_s=4.0)
    q = np.array([0.348133, 0.029057, -0.655308, -0.669724])
    start = SphereState.at_rest(0.0, 0.0, q / np.linalg.norm(q))
    with pytest.raises(GimbalSingularityError, match='gimbal rate of .* > max_gimbal_rate'):
        plan_polyline(start, [(0.5, 0.0)], PARAMS, limits,
                      dataclasses.replace(checked, auto_tack=False))
    unchecked = plan_polyline(start, [(0.5, 0.0)], PARAMS, limits,
                              ReferenceOptions(max_gimbal_rate_rad_s=0.0, auto_tack=False))
    tacked = plan_polyline(start, [(0.5, 0.0)], PARAMS, limits, checked)
    out = {}
    for name, traj in (('unchecked', unchecked), ('tacked', tacked)):
        ts = np.arange(0.0, traj.duration, 0.0025)
        need = max(float(np.abs(traj.sample(t).q_dot).max()) for t in ts)
        res = run_closed_loop(traj, PARAMS, settle_s=2.0, actuator=ActuatorParams())
        out[name] = (need, max(_pendulum_rate(x) for x in res.state),
                     res.metrics(PARAMS.shell_radius).max_tracking_error)
    assert out['unchecked'][0] > ActuatorParams().rate_limit, out
    assert out['tacked'][0] <= checked.max_gimbal_rate_rad_s, out
    assert out['unchecked'][1] > 12.0 and out['unchecked'][2] > 0.01, (
        f'the motors cannot follow the unchecked plan: {out}')
    assert out['tacked'][1] < 2.0 and out['tacked'][2] < 1e-3, out
