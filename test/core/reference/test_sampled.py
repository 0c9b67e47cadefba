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

"""References rebuilt from fixed-rate samples (core/reference/sampled.py)."""

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.orientation import orientation_error
from ros_sphere_robot.core.reference import SampledTrajectory


@pytest.mark.parametrize('split', [False, True])
def test_sampled_trajectory_interpolates_the_analytic_reference(polyline_traj, split):
    """
    200 Hz samples rebuild the reference (swing ends on the grid: time quantum 5 ms).

    Uniform grid: the interval before each jump uses lower-order end values; split jumps
    (left and right limits at the same time) reproduce the jumps exactly.
    """
    traj = polyline_traj
    sampled = SampledTrajectory.from_trajectory(traj, 200.0, split_jumps=split)
    tt = np.linspace(-0.5, traj.duration + 0.5, 4001)
    a, b = traj.sample_many(tt), sampled.sample_many(tt)
    assert np.abs(a.position - b.position).max() < 1e-9
    quat_err = max(orientation_error(x, y) for x, y in zip(a.quaternion, b.quaternion))
    assert quat_err < 1e-6
    assert np.abs(a.omega - b.omega).max() < 1e-4
    assert np.abs(a.omega_dot - b.omega_dot).max() < 0.05
    assert np.abs(a.q - b.q).max() < 1e-6
    assert np.abs(a.q_dot - b.q_dot).max() < 1e-3
    assert np.abs(a.q_ddot - b.q_ddot).max() < 0.01
    assert np.abs(a.tau_ff - b.tau_ff).max() < 0.02 * np.abs(a.tau_ff).max(), \
        'torques are interpolated linearly (jumps reproduced exactly)'
    np.testing.assert_array_equal(a.segment[(tt > 0.01) & (tt < traj.duration - 0.01)],
                                  b.segment[(tt > 0.01) & (tt < traj.duration - 0.01)])
    np.testing.assert_allclose(sampled.segment_boundaries, traj.segment_boundaries)
    for k in range(0, tt.size, 97):  # the scalar path used by controllers is the same
        one = sampled.sample(tt[k])
        for name in ('position', 'quaternion', 'omega', 'q', 'q_dot', 'q_ddot', 'tau_ff'):
            np.testing.assert_allclose(getattr(one, name), getattr(b, name)[k], atol=1e-14)
        assert one.segment == b.segment[k]


def test_sampled_trajectory_rejects_bad_arrays(polyline_traj):
    arrays = polyline_traj.sample_rate(200.0)
    with pytest.raises(InvalidInputError, match='increasing'):
        SampledTrajectory(type(arrays)(**{**arrays.__dict__, 't': arrays.t[::-1].copy()}), 0.1)
    bad = arrays.q.copy()
    bad[3, 0] = np.nan
    with pytest.raises(InvalidInputError, match='q must be finite'):
        SampledTrajectory(type(arrays)(**{**arrays.__dict__, 'q': bad}), 0.1)
