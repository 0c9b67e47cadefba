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
Gimbal motor model of the simulated plant: a torque-speed (back-EMF) line and a rate governor.

The two gimbal motors are alike. Each maps a commanded torque ``tau`` [N m] about its gimbal
axis and its joint rate ``w`` = q_dot_k [rad/s] (the motor turns with the gimbal joint, so its
speed is the rate relative to the shell) to the torque it applies:

* **Torque-speed line** (a DC motor at its supply-voltage limit): in the direction of motion
  (``tau w > 0``) at most ``tau_max(w) = stall_torque (1 - |w| / no_load_speed)``, and none at
  or beyond ``no_load_speed``. The mechanical power a motor can add is then at most
  ``tau_max(w) |w| <= stall_torque no_load_speed / 4`` (at ``|w| = no_load_speed / 2``).
* **Braking** (``tau w <= 0``, and at rest) is allowed up to the full ``stall_torque``.
* **Rate governor** (a joint speed governor / end stop): while ``|w| > rate_limit`` the motor
  brakes with the full ``stall_torque`` against the motion, whatever is commanded. Merely
  removing the driving torque would not hold the limit: gravity on the pendulum and the
  reaction of the rolling shell keep accelerating the joint (docs/dynamics.md, "Actuator").

A command inside these bounds is returned unchanged (the same float, no arithmetic), so an
actuator that never limits leaves a simulation bit for bit as with an ideal actuator.

Where it acts: :class:`~ros_sphere_robot.core.simulation.SpherePlant` applies the limit once
per integration step (1 ms by default) with the gimbal rates at the start of that step, and
holds the result over the step (zero-order hold, like the command itself); the compiled plant
step calls :func:`axis_torque` between its RK4 steps. The limit is not applied inside the RK4
right-hand side, so the integrated right-hand side stays smooth.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from numba import njit
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['ActuatorParams', 'applied_torque', 'axis_torque', 'N_ACTUATOR']

N_ACTUATOR = 4  # length of ActuatorParams.as_array()


@dataclass(frozen=True)
class ActuatorParams:
    """
    Limits of the two gimbal motors (both alike); defaults for the example robot.

    The defaults leave the planned motions of the example robot untouched with margin and bound
    a runaway loop (docs/dynamics.md, "Actuator", has the measured figures behind them).

    Attributes
    ----------
    enabled : bool
        Apply the limits (False: the ideal actuator, every command applied as it is).
    stall_torque : float
        Peak torque at zero speed [N m]; also the largest braking torque.
    no_load_speed : float
        Joint rate at which the torque available in the direction of motion reaches zero
        [rad/s] (the end of the torque-speed line).
    rate_limit : float
        Joint rate beyond which the governor brakes with the stall torque [rad/s].

    """

    enabled: bool = param(True, unit='-',
                          description='Limit the gimbal motor torques (false: ideal motors).')
    stall_torque: float = param(2.0, unit='N m', low=1e-3, high=1000.0,
                                description='Peak motor torque at zero speed, and the largest '
                                            'braking torque.')
    no_load_speed: float = param(50.0, unit='rad/s', low=0.1, high=1e4,
                                 description='Gimbal rate at which the torque available in the '
                                             'direction of motion falls to zero (linear '
                                             'back-EMF torque-speed line).')
    rate_limit: float = param(30.0, unit='rad/s', low=0.1, high=1e4,
                              description='Gimbal rate governor: beyond it the motor brakes '
                                          'with the stall torque against the motion.')

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def peak_power(self) -> float:
        """Return the most mechanical power one motor can add [W], stall * no_load / 4."""
        return 0.25 * self.stall_torque * self.no_load_speed

    def as_array(self) -> NDArray[np.float64]:
        """
        Pack the actuator for the compiled plant step.

        Returns
        -------
        ndarray, shape (4,)
            (enabled as 1.0 or 0.0, stall_torque, no_load_speed, rate_limit).

        """
        return np.array([1.0 if self.enabled else 0.0, self.stall_torque, self.no_load_speed,
                         self.rate_limit], dtype=float)


@njit(cache=True)
def axis_torque(tau: float, w: float, stall: float, no_load: float,
                rate_limit: float) -> float:  # pragma: no cover
    """
    Return the torque one motor applies for the command ``tau`` at the joint rate ``w``.

    Parameters
    ----------
    tau : float
        Commanded torque [N m].
    w : float
        Joint rate q_dot_k [rad/s].
    stall, no_load, rate_limit : float
        ``ActuatorParams.stall_torque`` [N m], ``no_load_speed`` and ``rate_limit`` [rad/s].

    Returns
    -------
    float
        The applied torque [N m]; ``tau`` itself when no limit is active.

    """
    if w > rate_limit:
        return -stall
    if w < -rate_limit:
        return stall
    if tau * w > 0.0:
        cap = stall * (1.0 - abs(w) / no_load)
        if cap < 0.0:
            cap = 0.0
        if abs(tau) > cap:
            return math.copysign(cap, tau)
        return tau
    if tau > stall:
        return stall
    if tau < -stall:
        return -stall
    return tau


@njit(cache=True)
def _torques_kernel(tau: NDArray[np.float64], w: NDArray[np.float64], stall: float,
                    no_load: float, rate_limit: float,
                    out: NDArray[np.float64]) -> None:  # pragma: no cover
    for i in range(tau.shape[0]):
        out[i] = axis_torque(tau[i], w[i], stall, no_load, rate_limit)


def applied_torque(actuator: ActuatorParams | None, tau: ArrayLike,
                   q_dot: ArrayLike) -> NDArray[np.float64]:
    """
    Return the torques the motors apply for commands ``tau`` at the gimbal rates ``q_dot``.

    Parameters
    ----------
    actuator : ActuatorParams or None
        The motors; None (or ``enabled`` false) is the ideal actuator.
    tau : array_like, shape (..., 2) or any shape broadcastable with ``q_dot``
        Commanded torques [N m] (one element per motor).
    q_dot : array_like, broadcastable with ``tau``
        Gimbal rates [rad/s] at which the commands act.

    Returns
    -------
    ndarray
        Applied torques [N m], the broadcast shape of ``tau`` and ``q_dot``.

    Raises
    ------
    InvalidInputError
        Non-finite values, or shapes that do not broadcast.

    """
    try:
        t_arr, w_arr = np.broadcast_arrays(np.asarray(tau, dtype=float),
                                           np.asarray(q_dot, dtype=float))
    except ValueError as exc:
        raise InvalidInputError(f'tau and q_dot must broadcast: {exc}') from exc
    if not (np.all(np.isfinite(t_arr)) and np.all(np.isfinite(w_arr))):
        raise InvalidInputError('tau and q_dot must be finite')
    if actuator is None or not actuator.enabled:
        return np.array(t_arr, dtype=float)
    flat_t = np.ascontiguousarray(t_arr).ravel()
    out = np.empty_like(flat_t)
    _torques_kernel(flat_t, np.ascontiguousarray(w_arr).ravel(), actuator.stall_torque,
                    actuator.no_load_speed, actuator.rate_limit, out)
    return out.reshape(t_arr.shape)
