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

"""Gimbal angles from the pendulum direction (core/reference/gimbal.py)."""

import math

import numpy as np

from ros_sphere_robot.core.dynamics import accelerations
from ros_sphere_robot.core.kinematics import wrap_angle
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.reference import plan_polyline
from ros_sphere_robot.core.reference.gimbal import (gimbal_angles, gimbal_motion,
                                                    hanging_direction, start_gimbal)

from .common import PARAMS


def test_q1_follows_start_state_turns(planner):
    """The gimbal angles start at the start state's (unwrapped) q."""
    start = SphereState(q=np.array([4 * math.pi, 0.0]))
    traj = plan_polyline(start, [[0.2, 0.1]], PARAMS, planner=planner)
    np.testing.assert_allclose(traj.sample(0.0).q, [4 * math.pi, 0.0], atol=1e-12)


def test_start_on_the_other_gimbal_branch(planner):
    """Start at q = (pi, pi), which hangs the pendulum too (cos q2 < 0): stay on that branch."""
    start = SphereState(q=np.array([math.pi, math.pi]))
    traj = plan_polyline(start, [[0.3, 0.1]], PARAMS, planner=planner)
    np.testing.assert_allclose(traj.sample(0.0).q, [math.pi, math.pi], atol=1e-12)
    ref = traj.sample_many(np.linspace(0.0, traj.duration, 101))
    assert np.all(np.cos(ref.q[:, 1]) < 0.0)
    assert np.abs(ref.residual).max() < 1e-12
    for k in (20, 50, 80):
        acc = accelerations(PARAMS, ref.states()[k], ref.tau_ff[k])
        np.testing.assert_allclose(acc, np.concatenate([ref.omega_dot[k], ref.q_ddot[k]]),
                                   atol=1e-9)


def test_gimbal_motion_is_the_derivative_of_the_gimbal_angles():
    """On both branches: the angles of d, their rates and accelerations from d, d', d''."""
    def direction(t):
        q1, q2 = 0.3 + 0.8 * t + 0.2 * t * t, 0.4 * np.sin(2.0 * t)
        return np.column_stack([-np.sin(q1) * np.cos(q2), np.sin(q2), -np.cos(q1) * np.cos(q2)])

    t, h = np.linspace(0.0, 1.0, 11), 1e-4
    d, dp, dm = direction(t), direction(t + h), direction(t - h)
    d1, d2 = (dp - dm) / (2.0 * h), (dp - 2.0 * d + dm) / (h * h)
    q1 = 0.3 + 0.8 * t + 0.2 * t * t
    q2 = 0.4 * np.sin(2.0 * t)
    q_dot = np.column_stack([0.8 + 0.4 * t, 0.8 * np.cos(2.0 * t)])
    q_ddot = np.column_stack([np.full_like(t, 0.4), -1.6 * np.sin(2.0 * t)])
    for branch, q1_b, q2_b, sign in ((1.0, q1, q2, 1.0),
                                     (-1.0, q1 + math.pi, math.pi - q2, -1.0)):
        q1_raw, q2_out, rate, acc, c2 = gimbal_motion(branch, 2.0 * math.pi, d, d1, d2)
        np.testing.assert_allclose(wrap_angle(q1_raw - q1_b), 0.0, atol=1e-12)
        np.testing.assert_allclose(q2_out, q2_b + 2.0 * math.pi, atol=1e-12)
        np.testing.assert_allclose(gimbal_angles(branch, 2.0 * math.pi, d)[1], q2_out,
                                   atol=0.0)
        np.testing.assert_allclose(c2, branch * np.cos(q2), atol=1e-12)
        np.testing.assert_allclose(rate, q_dot * [1.0, sign], atol=1e-6)
        np.testing.assert_allclose(acc, q_ddot * [1.0, sign], atol=1e-4)


def test_the_start_gimbal_hangs_the_pendulum_on_the_start_states_branch():
    np.testing.assert_allclose(hanging_direction(np.array([0.0, 0.0, 0.0, 1.0])),
                               [0.0, 0.0, -1.0], atol=0.0)
    q, branch, q2_offset = start_gimbal(SphereState())
    np.testing.assert_allclose(q, [0.0, 0.0], atol=1e-15)
    assert branch == 1.0 and q2_offset == 0.0
    q, branch, _ = start_gimbal(SphereState(q=np.array([math.pi, math.pi])))
    np.testing.assert_allclose(q, [math.pi, math.pi], atol=1e-12)
    assert branch == -1.0
    q, branch, q2_offset = start_gimbal(SphereState(q=np.array([0.0, 2.0 * math.pi])))
    np.testing.assert_allclose(q, [0.0, 2.0 * math.pi], atol=1e-12)
    assert branch == 1.0 and q2_offset == 2.0 * math.pi
