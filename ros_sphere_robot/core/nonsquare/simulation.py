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
Closed-loop simulation of a non-square plant under its FAT controller, and run metrics.

Conventions
-----------
:func:`simulate` integrates the plant with a fixed-step classical RK4 at the controller rate,
the control held over each step (zero-order hold) and d(t) evaluated inside the stages, like a
sampled controller on a continuous plant (and like ``core/simulation.py``'s fixed-step mode).
A run is sampled at the controller rate: ``N + 1`` times and states, ``N`` inputs (held over
``[t_i, t_i+1)``), disturbances, estimates and Lyapunov values. The metrics
(:func:`residual_error`, :func:`convergence_time`) use the Euclidean norm of the state (or of
the selected components); for the unicycle the heading is wrapped first.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.errors import InvalidInputError, SimulationError
from ros_sphere_robot.core.kinematics import wrap_angle
from ros_sphere_robot.core.nonsquare.controller import FatNonSquareController
from ros_sphere_robot.core.nonsquare.systems import ControlAffineSystem

__all__ = ['SimulationResult', 'simulate', 'convergence_time', 'residual_error']

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SimulationResult:
    """
    A closed-loop run sampled at the controller rate.

    Attributes
    ----------
    t : ndarray, shape (N + 1,)
        Times [s].
    x : ndarray, shape (N + 1, n)
        States.
    u : ndarray, shape (N, m)
        Inputs held over [t_i, t_i+1).
    disturbance : ndarray, shape (N, m)
        d(t_i) (zeros without disturbance).
    estimate : ndarray, shape (N, m) or (N, n)
        W_hat^T z(t_i).
    weight_norm : ndarray, shape (N + 1,)
        ||W_hat||_F (0 at t_0).
    lyapunov : ndarray, shape (N,)
        Nominal V(x_i).

    """

    t: Array
    x: Array
    u: Array
    disturbance: Array
    estimate: Array
    weight_norm: Array
    lyapunov: Array


def simulate(system: ControlAffineSystem, controller: FatNonSquareController, x0: ArrayLike,
             duration_s: float, dt_s: float,
             disturbance: Callable[[float], ArrayLike] | None = None) -> SimulationResult:
    """
    Run the closed loop with fixed-step RK4 at the controller rate (zero-order-hold input).

    State components listed in ``system.angle_indices`` (if present) are wrapped to
    [-pi, pi) after each step.

    Parameters
    ----------
    system : ControlAffineSystem
        The true plant (may differ from the controller's model).
    controller : FatNonSquareController
        Controller; it is not reset here.
    x0 : array_like, shape (n,)
        Initial state.
    duration_s : float
        Simulated time [s] (> 0).
    dt_s : float
        Controller period and integration step [s] (> 0).
    disturbance : callable, optional
        d(t) -> shape (m,), the unknown input disturbance; zero if omitted.

    Returns
    -------
    SimulationResult
        The sampled run.

    Raises
    ------
    InvalidInputError
        Bad ``x0``, ``duration_s`` or ``dt_s``.
    SimulationError
        The state became non-finite.

    """
    n, m = system.n_states, system.n_inputs
    x = np.asarray(x0, dtype=float).copy()
    if x.shape != (n,) or not np.all(np.isfinite(x)):
        raise InvalidInputError(f'x0 must be a finite array of shape ({n},), got {x0!r}')
    if not (math.isfinite(duration_s) and duration_s > 0 and math.isfinite(dt_s) and dt_s > 0):
        raise InvalidInputError(f'duration_s and dt_s must be positive, got {duration_s}, {dt_s}')
    steps = int(round(duration_s / dt_s))
    angles = tuple(getattr(system, 'angle_indices', ()))
    out_dim = controller.estimator.n_outputs

    def dist(t: float) -> Array:
        if disturbance is None:
            return np.zeros(m)
        return np.asarray(disturbance(t), dtype=float).reshape(m)

    def rhs(t: float, xx: Array, u: Array) -> Array:
        return system.drift(xx) + system.input_matrix(xx) @ (u + dist(t))

    ts = np.arange(steps + 1) * dt_s
    xs = np.empty((steps + 1, n))
    us = np.empty((steps, m))
    ds = np.empty((steps, m))
    est = np.empty((steps, out_dim))
    norms = np.empty(steps + 1)
    vs = np.empty(steps)
    xs[0] = x
    norms[0] = controller.estimator.weight_norm
    h = dt_s
    for i in range(steps):
        t = float(ts[i])
        u, diag = controller.update(t, h, x)
        k1 = rhs(t, x, u)
        k2 = rhs(t + h / 2, x + h / 2 * k1, u)
        k3 = rhs(t + h / 2, x + h / 2 * k2, u)
        k4 = rhs(t + h, x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        for j in angles:
            x[j] = wrap_angle(x[j])
        if not np.all(np.isfinite(x)):
            raise SimulationError(f'state became non-finite at t = {t + h:.3f} s')
        xs[i + 1] = x
        us[i] = u
        ds[i] = dist(t)
        est[i] = diag.estimate
        norms[i + 1] = diag.weight_norm
        vs[i] = diag.lyapunov
    return SimulationResult(t=ts, x=xs, u=us, disturbance=ds, estimate=est, weight_norm=norms,
                            lyapunov=vs)


def residual_error(result: SimulationResult, tail_s: float,
                   columns: slice | None = None) -> float:
    """
    Return the RMS of |x| over the last ``tail_s`` seconds of a run.

    Parameters
    ----------
    result : SimulationResult
        The run.
    tail_s : float
        Length of the final window [s].
    columns : slice, optional
        State components to include (default all).

    Returns
    -------
    float
        sqrt(mean_t |x(t)|^2) over the window.

    """
    sel = result.t >= result.t[-1] - tail_s
    x = result.x[sel] if columns is None else result.x[sel][:, columns]
    return float(math.sqrt(np.mean(np.sum(x * x, axis=1))))


def convergence_time(result: SimulationResult, threshold: float,
                     columns: slice | None = None) -> float:
    """
    Return the first time after which |x| stays below ``threshold`` (inf if never).

    Parameters
    ----------
    result : SimulationResult
        The run.
    threshold : float
        Bound on the Euclidean norm of the (selected) state.
    columns : slice, optional
        State components to include (default all).

    Returns
    -------
    float
        Time [s], or ``inf`` if the final sample is above the threshold.

    """
    x = result.x if columns is None else result.x[:, columns]
    above = np.nonzero(np.linalg.norm(x, axis=1) >= threshold)[0]
    if above.size == 0:
        return float(result.t[0])
    if above[-1] == len(result.t) - 1:
        return math.inf
    return float(result.t[above[-1] + 1])
