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

"""The planner's compiled kernels (core/_planner_kernels.py): the fibre-acceleration jets."""

import numpy as np

from ros_sphere_robot.core import _planner_kernels as _kernels
from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.reduced import CartPole, HoopPendulum, PlanarBallbot

SYSTEMS = [HoopPendulum.from_sphere(SphereParams()), CartPole(), PlanarBallbot()]


def test_second_derivatives_of_the_compiled_fibre_acceleration():
    """_jet2's Hessian terms equal central differences of the gradient of the jet."""
    rng = np.random.default_rng(3)
    for system in SYSTEMS:
        kind, par = system._kernel_spec()
        for _ in range(20):
            z = np.array([rng.uniform(-1.2, 1.2), rng.uniform(-3, 3), rng.uniform(-30, 30)])
            full = _kernels._jet2(kind, par, *z)
            np.testing.assert_allclose(full[:4], _kernels._jet(kind, par, *z), rtol=1e-14,
                                       atol=1e-14)
            F, F_th, F_thd, F_u = system.fibre_jet(*z)
            np.testing.assert_allclose(full[:4], [F, F_th, F_thd, F_u], rtol=1e-12, atol=1e-12)
            hess = np.empty((3, 3))
            for k in range(3):
                e = np.zeros(3)
                e[k] = 1e-5 * max(1.0, abs(z[k]))
                hess[:, k] = (np.array(_kernels._jet(kind, par, *(z + e))[1:])
                              - np.array(_kernels._jet(kind, par, *(z - e))[1:])) / (2 * e[k])
            F_tt, F_td, F_tu, F_dd = full[4:]
            expect = np.array([[F_tt, F_td, F_tu], [F_td, F_dd, 0.0], [F_tu, 0.0, 0.0]])
            np.testing.assert_allclose(hess, expect, rtol=1e-6,
                                       atol=1e-6 * np.abs(expect).max(), err_msg=system.name)
