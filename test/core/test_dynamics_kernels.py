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

"""core/_dynamics_kernels.py: the compiled model equals its Python API and conserves energy."""

import numpy as np

from ros_sphere_robot.core import _dynamics_kernels as K
from ros_sphere_robot.core.dynamics import (accelerations, dynamics_blocks, energy,
                                            gravity_of, params_array)
from ros_sphere_robot.core.model import SphereParams, STATE_SIZE

P = SphereParams()


def _random_state(rng):
    x = np.zeros(STATE_SIZE)
    x[0:2] = rng.normal(size=2)
    q = rng.normal(size=4)
    x[2:6] = q / np.linalg.norm(q)
    x[6:9] = rng.normal(size=3)
    x[9:11] = rng.uniform(-1.2, 1.2, 2)
    x[11:13] = rng.normal(size=2)
    return x


def test_blocks_energy_and_accelerations_equal_the_python_api():
    rng = np.random.default_rng(7)
    p, g = params_array(P), gravity_of(P)
    for _ in range(10):
        x = _random_state(rng)
        H, h = np.empty((5, 5)), np.empty(5)
        K._blocks_kernel(p, g, x, H, h)
        H_api, h_api = dynamics_blocks(P, x)
        np.testing.assert_allclose(H, H_api, atol=1e-14)
        np.testing.assert_allclose(h, h_api, atol=1e-14)
        np.testing.assert_allclose(H, H.T, atol=1e-14, err_msg='the mass matrix is symmetric')
        assert np.all(np.linalg.eigvalsh(H) > 0.0), 'and positive definite'
        assert K._energy_kernel(p, g, x) == energy(P, x)
        tau = rng.normal(size=2)
        a = accelerations(P, x, tau)
        np.testing.assert_allclose(H @ a + h, [0.0, 0.0, 0.0, *tau], atol=1e-11)


def test_rk4_kernel_conserves_energy_without_torque():
    rng = np.random.default_rng(8)
    x = _random_state(rng)
    x[6:9] *= 0.3
    p, g = params_array(P), gravity_of(P)
    out = np.empty(STATE_SIZE)
    work = np.empty(K.WORK_SIZE)
    limits = np.array([1e3, 1e3, 1e-6])              # omega, q_dot bounds; |cos q2| floor
    e0 = energy(P, x)
    status = K._rk4_kernel(p, g, np.zeros(K.N_PERTURBATION), x, np.zeros(2), 0.0, 1e-3, 1000,
                           limits, work, out)
    assert status == 0
    assert abs(energy(P, out) - e0) < 1e-7 * max(1.0, abs(e0)), 'RK4 at 1 ms, 1 s, no torque'
