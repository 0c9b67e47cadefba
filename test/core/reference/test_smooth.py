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

"""The approximate smooth mode (core/reference/smooth.py)."""

import numpy as np

from ros_sphere_robot.core.reference import plan_smooth, SmoothOptions

from .common import PARAMS, START


def test_smooth_mode_is_approximate(planner):
    """
    Smooth mode: rolls through a rounded corner without stopping; exact only where straight.

    The kinematics are exact (rolling without slip or spin, end at the goal, at rest), the
    residual of the shell equations vanishes on the straight parts and is comparable to the
    drive torque in the corner (THESIS_NOTES Sec. 4: the pendulum cannot supply it).
    """
    goal = np.array([1.3, 0.3])
    smooth = plan_smooth(START, [[0.5, 0.0], [0.9, 0.3], goal], PARAMS, planner=planner,
                         options=SmoothOptions(sample_rate_hz=500.0))
    end = smooth.sample(smooth.duration + 1.0)
    np.testing.assert_allclose(end.position, goal, atol=1e-9)
    A = smooth.arrays
    moving = np.linalg.norm(A.omega, axis=1) > 1e-6
    stops = np.flatnonzero(~moving[1:-1]) + 1
    assert stops.size == 0 or A.t[stops].min() > A.t[moving].max(), 'no stop inside the path'
    v = PARAMS.shell_radius * np.column_stack([A.omega[:, 1], -A.omega[:, 0]])
    np.testing.assert_allclose(np.gradient(A.position, A.t, axis=0)[5:-5], v[5:-5], atol=2e-3)
    assert np.abs(A.omega[:, 2]).max() < 1e-12, 'no spin'
    bounds = smooth.segment_boundaries
    straight = (A.t > 0.05) & (A.t < 0.8 * bounds[1])
    assert np.abs(A.residual[straight]).max() < 1e-3
    assert np.abs(A.residual).max() > 0.2 * np.abs(A.tau_ff).max(), \
        'in the corner the shell needs moments the in-plane pendulum does not give'
