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

"""Shared by the reference tests: the model, a start, a polyline, an open-loop run."""

import numpy as np

from ros_sphere_robot.core.dynamics import CompiledDynamics
from ros_sphere_robot.core.model import SphereParams, SphereState

__all__ = ['PARAMS', 'START', 'POLYLINE', 'rk4_open_loop']

PARAMS = SphereParams()
START = SphereState.at_rest()
# three segments with turns of 30-60 degrees: away from the gimbal singularity
POLYLINE = np.array([[0.3, 0.1], [0.6, -0.1], [0.9, 0.15]])


def rk4_open_loop(traj, x0, dt):
    """
    Apply the feedforward torques open loop to the 3-D model with fixed-step RK4.

    The torque is evaluated at the RK4 stage times (left limit at the end of an interval),
    not held, so the open-loop error converges at fourth order; swing ends lie on the grid.
    """
    model = CompiledDynamics(PARAMS)
    n = int(round(traj.duration / dt))
    ts = np.arange(n + 1) * dt
    tau0 = traj.sample_many(ts[:-1], 'right').tau_ff
    taum = traj.sample_many(ts[:-1] + 0.5 * dt).tau_ff
    tau1 = traj.sample_many(ts[1:], 'left').tau_ff
    x = np.array(x0, dtype=float)
    out = np.empty((n + 1, 13))
    out[0] = x
    for k in range(n):
        k1 = model.derivative(x, tau0[k])
        k2 = model.derivative(x + 0.5 * dt * k1, taum[k])
        k3 = model.derivative(x + 0.5 * dt * k2, taum[k])
        k4 = model.derivative(x + dt * k3, tau1[k])
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        x[2:6] /= np.linalg.norm(x[2:6])
        out[k + 1] = x
    return ts, out
