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

"""Shared by the planner tests: the three base-fibre systems and an independent integrator."""

from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.reduced import CartPole, HoopPendulum, PlanarBallbot
from scipy.integrate import solve_ivp

HOOP = HoopPendulum.from_sphere(SphereParams())
SYSTEMS = [HOOP, CartPole(), PlanarBallbot()]
IDS = [s.name for s in SYSTEMS]


def integrate_fibre(plan, t_eval):
    """Integrate phi_ddot = F(theta(t), ...) independently of the planner's quadrature."""
    system = plan.system

    def rhs(t, y):
        th, thd, thdd, _ = plan.base(t)
        return [y[1], float(system.fibre_acceleration(th, thd, thdd))]

    sol = solve_ivp(rhs, (0.0, plan.duration), [0.0, 0.0], method='DOP853', t_eval=t_eval,
                    rtol=1e-13, atol=1e-13)
    assert sol.success
    return sol.y
