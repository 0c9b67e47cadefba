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
Nominal stabilising laws of the non-square plants, each with its Lyapunov function.

Conventions
-----------
A :class:`NominalLaw` gives ``u_0(x)`` (shape ``(m,)``), a Lyapunov function ``V(x)`` of its
closed loop and the gradient of ``V`` the adaptation uses (shape ``(n,)``); a law may hold a
discrete mode, updated once per step by ``update_mode(x)`` before the rest and cleared by
``reset()``. The goal is the origin.

* :class:`LinearNominal`: ``u_0 = M v``, ``v = -Lambda x`` (so ``u_0 = -K x``),
  ``V = 1/2 x^T P x`` (:mod:`ros_sphere_robot.core.nonsquare.design`).
* :class:`PolarNominal` (the unicycle, below).

Unicycle
--------
Brockett's condition rules out smooth static state feedback for the unicycle's point
stabilisation, so :class:`PolarNominal` uses the discontinuous polar-coordinate change of
Aicardi, Casalino, Bicchi and Balestrino (1995): distance e, goal-vector angle theta,
heading error alpha = theta - phi, with u = gamma cos(alpha) e,
omega = k alpha + gamma cos(alpha) sin(alpha) / alpha (alpha + h theta) and
V = 1/2 (lambda e^2 + alpha^2 + h theta^2), V_dot = -lambda gamma cos^2(alpha) e^2 - k alpha^2.
Two additions of ours, needed in simulation: near e = 0 theta is ill-defined, so inside
``dock_radius`` the law docks (longitudinal error and heading, V = 1/2 (lambda e^2 + phi^2))
until the robot leaves ``undock_radius`` (hysteresis); and by default FAT adapts only while
docking, because the polar gradient has 1/e terms and a discontinuous theta and adapting there
made the weights wander. The disturbance acts on the inputs (u + d_v, omega + d_omega).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.kinematics import wrap_angle
from ros_sphere_robot.core.nonsquare.design import WeightMatrices
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['NominalLaw', 'LinearNominal', 'PolarGains', 'PolarNominal', 'polar_coordinates']

Array = NDArray[np.float64]


class NominalLaw(Protocol):
    """A nominal stabilising law u_0(x) with a Lyapunov function V(x) of its closed loop."""

    def reset(self) -> None:
        """Forget any internal mode."""
        ...

    def update_mode(self, x: Array) -> None:
        """Update any discrete mode from the state (called once per step, before the rest)."""
        ...

    def control(self, x: Array) -> Array:
        """Return u_0(x), shape (m,)."""
        ...

    def lyapunov(self, x: Array) -> float:
        """Return V(x)."""
        ...

    def gradient(self, x: Array) -> Array:
        """
        Return the gradient of V the adaptation uses, shape (n,).

        Normally grad V(x); a law may regularise it or return zeros where it does not adapt.
        """
        ...


class LinearNominal:
    """
    Linear nominal law u_0 = M v, v = -Lambda x (so u_0 = -K x), V = 1/2 x^T P x.

    Parameters
    ----------
    weights : WeightMatrices
        From :func:`design_weight_matrices`.

    """

    def __init__(self, weights: WeightMatrices) -> None:
        self.weights = weights

    def reset(self) -> None:
        """Do nothing (no internal mode)."""

    def update_mode(self, x: Array) -> None:
        """Do nothing (no internal mode)."""

    def auxiliary_input(self, x: Array) -> Array:
        """Return the auxiliary input v = -Lambda x, shape (n,)."""
        return -self.weights.Lambda @ x

    def control(self, x: Array) -> Array:
        """Return u_0 = M v, shape (m,)."""
        return self.weights.M @ self.auxiliary_input(x)

    def lyapunov(self, x: Array) -> float:
        """Return V = 1/2 x^T P x."""
        return 0.5 * float(x @ self.weights.P @ x)

    def gradient(self, x: Array) -> Array:
        """Return grad V = P x."""
        return self.weights.P @ x


@dataclass(frozen=True)
class PolarGains:
    """Gains of Aicardi et al.'s (1995) unicycle law, its Lyapunov function and docking (ours)."""

    gamma: float = param(1.0, unit='1/s', low=1e-6, high=1e3,
                         description='Distance gain gamma: u = gamma cos(alpha) e.')
    k: float = param(3.0, unit='1/s', low=1e-6, high=1e3,
                     description='Heading-error gain k.')
    h: float = param(2.0, unit='', low=1e-6, high=1e3,
                     description='Weight h of the goal-vector angle theta.')
    distance_weight: float = param(3.0, unit='1/m^2', low=1e-6, high=1e6,
                                   description='lambda in V = 1/2 (lambda e^2 + alpha^2 + '
                                               'h theta^2); only the adaptation uses it.')
    regularisation: float = param(0.05, unit='m', low=0.0, high=10.0,
                                  description='e_r: 1/e in grad V is replaced by '
                                              'e / (e^2 + e_r^2) (bounded adaptation near the '
                                              'goal).')
    dock_radius: float = param(0.03, unit='m', low=0.0, high=10.0,
                               description='Entering this distance switches to docking '
                                           '(longitudinal and heading regulation), since the '
                                           'goal-vector angle is ill-defined near e = 0 '
                                           '(0: never).')
    undock_radius: float = param(0.1, unit='m', low=0.0, high=10.0,
                                 description='Leaving this distance switches back to the polar '
                                             'law (hysteresis; must be >= dock_radius).')
    adapt_outside_dock: bool = param(False, unit='-',
                                     description='Adapt also under the polar law (true) or '
                                                 'only while docking (false: the polar '
                                                 'gradient has 1/e terms and a discontinuous '
                                                 'theta, and transients excite the weights).')

    def __post_init__(self) -> None:
        check_fields(self)
        if self.undock_radius < self.dock_radius:
            raise ParameterError(f'PolarGains.undock_radius = {self.undock_radius} m must be '
                                 f'>= dock_radius = {self.dock_radius} m')


def polar_coordinates(x: ArrayLike) -> tuple[float, float, float]:
    """
    Return Aicardi's (e, alpha, theta) of a unicycle state (x, y, phi), goal at the origin.

    e = |(x, y)| [m]; theta = atan2(-y, -x), direction of the vector from the robot to the goal
    [rad]; alpha = theta - phi wrapped to [-pi, pi) [rad]. At e = 0, theta = 0 and
    alpha = -phi (wrapped).
    """
    arr = np.asarray(x, dtype=float)
    e = math.hypot(arr[0], arr[1])
    theta = math.atan2(-arr[1], -arr[0]) if e > 0.0 else 0.0
    return e, wrap_angle(theta - arr[2]), theta


class PolarNominal:
    """
    Aicardi et al. (1995) unicycle point stabiliser in polar coordinates, with docking.

    In (e, alpha, theta): e_dot = -u cos(alpha), alpha_dot = u sin(alpha) / e - omega,
    theta_dot = u sin(alpha) / e. The law u = gamma cos(alpha) e,
    omega = k alpha + gamma cos(alpha) sinc(alpha) (alpha + h theta) gives
    V_dot = -lambda gamma cos^2(alpha) e^2 - k alpha^2 <= 0 for
    V = 1/2 (lambda e^2 + alpha^2 + h theta^2), and (e, alpha, theta) -> 0 from any e > 0.

    Docking (ours; inside ``dock_radius`` until the robot leaves ``undock_radius``):
    u = -gamma p with p = x cos(phi) + y sin(phi) the longitudinal error and
    omega = -(k + gamma) phi, which continues the polar law's heading gain at theta = 0, and
    V = 1/2 (lambda e^2 + phi^2) gives V_dot = -lambda gamma p^2 - (k + gamma) phi^2 <= 0; the
    lateral error (below ``dock_radius``) is left as it is. The mode is a discrete state
    updated by :meth:`update_mode` and cleared by :meth:`reset`.

    Parameters
    ----------
    gains : PolarGains
        gamma, k, h, lambda and the 1/e regularisation of the gradient.

    References
    ----------
    M. Aicardi, G. Casalino, A. Bicchi, A. Balestrino, "Closed loop steering of unicycle-like
    vehicles via Lyapunov techniques", IEEE Robotics & Automation Magazine 2(1), 1995.

    """

    def __init__(self, gains: PolarGains | None = None) -> None:
        self.gains = gains if gains is not None else PolarGains()
        self._docked = False

    def reset(self) -> None:
        """Leave the docking mode."""
        self._docked = False

    def update_mode(self, x: Array) -> None:
        """Switch between the polar law and docking (hysteresis on the distance e)."""
        e = math.hypot(x[0], x[1])
        if self._docked:
            self._docked = e <= self.gains.undock_radius
        else:
            self._docked = e < self.gains.dock_radius

    @property
    def docked(self) -> bool:
        """Return whether the law is in docking mode."""
        return self._docked

    def control(self, x: Array) -> Array:
        """Return (u [m/s], omega [rad/s])."""
        g = self.gains
        if self._docked:
            phi = wrap_angle(x[2])
            longitudinal = x[0] * math.cos(phi) + x[1] * math.sin(phi)
            return np.array([-g.gamma * longitudinal, -(g.k + g.gamma) * phi])
        e, alpha, theta = polar_coordinates(x)
        ca = math.cos(alpha)
        sinc = math.sin(alpha) / alpha if alpha != 0.0 else 1.0
        return np.array([g.gamma * ca * e,
                         g.k * alpha + g.gamma * ca * sinc * (alpha + g.h * theta)])

    def lyapunov(self, x: Array) -> float:
        """Return V = 1/2 (lambda e^2 + alpha^2 + h theta^2); docking: 1/2 (lambda e^2 + phi^2)."""
        g = self.gains
        if self._docked:
            return 0.5 * (g.distance_weight * (x[0] ** 2 + x[1] ** 2) + wrap_angle(x[2]) ** 2)
        e, alpha, theta = polar_coordinates(x)
        return 0.5 * (g.distance_weight * e * e + alpha * alpha + g.h * theta * theta)

    def gradient(self, x: Array) -> Array:
        """
        Return the gradient the adaptation uses, in (x, y, phi) coordinates.

        Docking: grad of 1/2 (lambda e^2 + phi^2). Polar law: zero unless
        ``adapt_outside_dock``, then grad V with 1/e regularised (see :class:`PolarGains`).
        """
        g = self.gains
        if self._docked:
            return np.array([g.distance_weight * x[0], g.distance_weight * x[1], wrap_angle(x[2])])
        if not g.adapt_outside_dock:
            return np.zeros(3)
        e, alpha, theta = polar_coordinates(x)
        if e == 0.0:
            return np.array([0.0, 0.0, -alpha])
        inv_e = e / (e * e + g.regularisation ** 2)
        ex, ey = x[0] / e, x[1] / e          # grad e
        tx, ty = -ey * inv_e, ex * inv_e     # grad theta = (-y, x) / e^2
        c_theta = alpha + g.h * theta         # alpha and theta both move with theta
        return np.array([g.distance_weight * e * ex + c_theta * tx,
                         g.distance_weight * e * ey + c_theta * ty, -alpha])
